"""The command line: ``spherebot-mj`` (:mod:`.main`) and one module per command
(:mod:`.simulate` with ``model`` and ``scenario``, :mod:`.validate` with ``report``,
:mod:`.render`, :mod:`.sweep`). Thin: each parses, calls the library and prints."""

from .main import main

__all__ = ["main"]
