"""spherebot-mj: does the paper's geometric controller for a rolling spherical robot
still work under real contact physics? MuJoCo against two idealized models.

Layers, each importing only from those before it:
``errors``, ``so3`` -> ``scenario`` -> ``control`` -> ``sim`` -> ``checks`` ->
``validate``, ``sweep`` -> ``report``, ``video`` -> ``cli``.
"""

from ._version import __version__

__all__ = ["__version__"]
