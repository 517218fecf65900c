"""Validation at the edges: one place that turns bad numbers into clear errors.

Every public constructor in the project checks its inputs with these helpers so
that a bad value raises ``ValueError`` naming the field, the value and what is
allowed (ARCHITECTURE.md, "Validation at the edges").
"""
from __future__ import annotations

import math
from typing import Any

__all__ = ["check_finite", "check_range", "check_positive", "check_choice"]


def _fmt(value: Any) -> str:
    try:
        return f"{float(value):.6g}"
    except (TypeError, ValueError):
        return repr(value)


def check_finite(name: str, value: Any) -> float:
    """Return ``value`` as float; raise ValueError if it is not a finite real number."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r} is not a number") from None
    if isinstance(value, bool):
        raise ValueError(f"{name} = {value!r} is not a number")
    if not math.isfinite(x):
        raise ValueError(f"{name} = {_fmt(value)} is not finite; a finite number is required")
    return x


def check_range(name: str, value: Any, lo: float | None, hi: float | None, unit: str = "") -> float:
    """Return ``value`` as float if ``lo <= value <= hi`` (either bound may be None).

    The error names the field, the value and the allowed interval, e.g.
    ``Rc = 7 mm is outside the allowed range [2.5, 4] mm``.
    """
    x = check_finite(name, value)
    u = f" {unit}" if unit else ""
    if (lo is not None and x < lo) or (hi is not None and x > hi):
        lo_s = "-inf" if lo is None else f"{lo:.6g}"
        hi_s = "inf" if hi is None else f"{hi:.6g}"
        raise ValueError(f"{name} = {_fmt(x)}{u} is outside the allowed range [{lo_s}, {hi_s}]{u}")
    return x


def check_positive(name: str, value: Any, unit: str = "", allow_zero: bool = False) -> float:
    """Return ``value`` as float if it is > 0 (or >= 0 with ``allow_zero``)."""
    x = check_finite(name, value)
    u = f" {unit}" if unit else ""
    if x < 0 or (x == 0 and not allow_zero):
        rel = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name} = {_fmt(x)}{u} must be {rel}")
    return x


def check_choice(name: str, value: Any, choices) -> Any:
    """Return ``value`` if it is one of ``choices``; otherwise name the allowed values."""
    if value not in choices:
        raise ValueError(f"{name} = {value!r} is not allowed; choose one of {sorted(map(str, choices))}")
    return value
