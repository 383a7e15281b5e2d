"""Progress bars for long commands (tqdm on stderr, terminals only)."""

from __future__ import annotations

import contextlib
import sys
from collections.abc import Callable, Iterator


@contextlib.contextmanager
def progress_bar(total: float, label: str, unit: str = "s") -> Iterator[Callable[[float], None]]:
    """A tqdm bar on stderr (terminals only) that appears when the work takes over a second."""
    from tqdm import tqdm

    with tqdm(
        total=round(total, 6), desc=label, unit=unit, delay=1.0, leave=False, file=sys.stderr,
        disable=None,  # bars on terminals only; logs get the per-run lines
        bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.0f}/{total:.0f} {unit} [{elapsed}<{remaining}]",
    ) as bar:

        def update(done: float) -> None:
            bar.update(max(0.0, min(done, total) - bar.n))

        yield update
