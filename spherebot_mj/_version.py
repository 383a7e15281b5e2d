"""The package version (one place; read by the trajectory metadata and the CLI)."""

__version__ = "0.1.0"
