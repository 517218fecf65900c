"""Shared runs of the CCM examples (01–19 Chapter 2, 50–59 Chapter 5; issue 15).

Each FE run is cached per process, so examples that read the same strokes or the
same CJ (ζUD, gap closure and stresses of one design) solve it once. ``quick``
selects the coarse mesh (CI) and fewer increments; the full variant uses the
default mesh (graded since issue 17 session 9; 1–3.5 % stiff in φ against a 0.6 mm ring mesh,
docs/decisions.md "Graded CCM mesh").
"""
from __future__ import annotations

import math
from functools import lru_cache

__all__ = ["strokes", "joint", "row", "print_rows", "mesh_name", "YIELD_PA"]

YIELD_PA = 45e6  # App. C yield stress = the cutoff stress of Tables 2.2 / 5.2


def mesh_name(quick: bool) -> str:
    return "coarse" if quick else "default"


@lru_cache(maxsize=None)
def strokes(preset: str, quick: bool = False):
    """Upstroke and downstroke (SPEC §4, App. A.2: ±0.635 N·m with +0.1 N·m sweep) of a
    preset's §2.3/§5.3 FE geometry (no spar bores): (design, CCMResponse)."""
    from geometry.ccm import design_preset, plain
    from solvers.fe import mesh_design
    from solvers.fe.results import standard_cases
    from solvers.fe.solver import FESolver
    d = plain(design_preset(preset))
    m = mesh_design(d, mesh_name(quick))
    return d, FESolver(m).run(standard_cases(n_steps=6 if quick else 10))


@lru_cache(maxsize=None)
def joint(preset: str, quick: bool = False):
    """The CJ (solvers.fe.joint_from_design) of a preset as the CLI builds it."""
    from geometry.ccm import design_preset
    from solvers.fe import joint_from_design
    return joint_from_design(design_preset(preset), mesh=mesh_name(quick), steps=6 if quick else 10)


def row(table: str, quantity: str, seed, ours, unit: str, command: str, rtol=None, atol=None,
        cause: str = "") -> dict:
    """One row of the examples contract; ``cause`` is required when |ours/seed − 1| > 0.15 (a row
    without one says so in its cause rather than raising, so a long run never loses its rows)."""
    r = {"table": table, "quantity": quantity, "seed": seed, "ours": None if ours is None else float(ours),
         "unit": unit, "command": command, "cause": cause, "rtol": rtol, "atol": atol}
    if seed not in (None, 0) and ours is not None and abs(float(ours) / float(seed) - 1.0) > 0.15 and not cause:
        r["cause"] = "differs by more than 15 %; no cause recorded for this case"
    return r


def print_rows(rows: list[dict]) -> None:
    """Aligned table (falls back here until examples/_rows.py is merged)."""
    try:
        from examples._rows import print_rows as pr
    except ImportError:
        pr = None
    if pr is not None:
        return pr(rows)
    cols = ("table", "quantity", "seed", "ours", "unit", "cause")
    fmt = lambda v: "" if v is None else (f"{v:.4g}" if isinstance(v, float) else str(v))
    w = {c: max(len(c), *(len(fmt(r.get(c))) for r in rows)) for c in cols}
    print("  ".join(c.ljust(w[c]) for c in cols))
    for r in rows:
        print("  ".join(fmt(r.get(c)).ljust(w[c]) for c in cols))


def deg(x: float) -> float:
    return math.degrees(x)
