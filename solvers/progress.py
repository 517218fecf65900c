"""One progress/cancel type for all long work (ARCHITECTURE.md habits).

A solver takes ``progress: Progress | None``; it calls ``progress(fraction, message)``
now and then. The callback raises :class:`Cancelled` to stop the work; solvers let
it propagate (after leaving any on-disk state consistent). The CLI shows a bar on
stderr, the GUI a progress bar, tests pass ``None``.
"""
from __future__ import annotations

import sys
from typing import Callable, Optional

__all__ = ["Progress", "Cancelled", "report", "stderr_progress"]

Progress = Callable[[float, str], None]


class Cancelled(Exception):
    """Raised by a progress callback to stop long work."""


def report(progress: Optional[Progress], fraction: float, message: str = "") -> None:
    """Call ``progress`` if given; fraction is clipped to [0, 1]."""
    if progress is not None:
        progress(min(1.0, max(0.0, float(fraction))), message)


def stderr_progress(width: int = 30) -> Progress:
    """A text progress bar on stderr (CLI)."""
    def cb(fraction: float, message: str) -> None:
        n = int(round(fraction * width))
        sys.stderr.write(f"\r[{'#' * n}{'.' * (width - n)}] {100 * fraction:5.1f}% {message[:60]:<60}")
        if fraction >= 1.0:
            sys.stderr.write("\n")
        sys.stderr.flush()
    return cb
