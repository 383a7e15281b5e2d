"""spherebot-mj: does the paper's geometric controller for a rolling spherical robot
still work under real contact physics? MuJoCo against two idealized models."""

__version__ = "0.1.0"
