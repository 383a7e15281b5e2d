"""Command line: ``spherebot-mj simulate | model | scenario | laws | validate | report | render``,
``view`` and ``sweep``.

Thin: parses, calls the library, prints. Exit status: 0 success, 1 a run failed
(diverged) or a required check failed, 2 a user error (one line on stderr, no
traceback).
"""

from __future__ import annotations

import argparse
import sys
import warnings
from typing import Any, NoReturn

from .._version import __version__
from ..errors import SimulationError, SpherebotError, SpherebotWarning, UsageError


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line, exit 2, like every user error
        raise UsageError(f"{self.prog}: {message} (see --help)")


def _warn_line(message: Any, category: Any, *_args: Any, **_kw: Any) -> None:
    prefix = "warning" if issubclass(category, SpherebotWarning) else category.__name__
    print(f"{prefix}: {message}", file=sys.stderr)


def build_parser() -> argparse.ArgumentParser:
    from . import render, simulate, sweep, validate, view

    p = _Parser(prog="spherebot-mj", description="Does the paper's geometric controller for a "
                "rolling spherical robot survive contact physics? MuJoCo against two idealized models.")
    p.add_argument("--version", action="version", version=f"spherebot-mj {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for command in (simulate, validate, render, view, sweep):
        command.add(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    warnings.showwarning = _warn_line
    try:
        from ..video.encode import check_gl_env

        check_gl_env()  # an invalid MUJOCO_GL makes importing mujoco itself fail
        args = build_parser().parse_args(argv)
        return int(args.func(args))
    except SimulationError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    except SpherebotError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted: validate and sweep keep what they finished and resume from it when "
              "run again", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
