"""Shared CLI design arguments (SPEC §9), reused by ``geometry``, ``fe`` and ``cj``::

    (--preset P | btscm|fscm --phi-c DEG --phi-j DEG [--theta-a DEG] --rc MM --rt MM [--gap MM])

``add_design_arguments(parser)`` adds them; ``design_from_args(args)`` returns a
:class:`geometry.ccm.CCMDesign` or raises ValueError naming what is wrong.
Degrees and millimetres here; SI inside.
"""
from __future__ import annotations

import argparse

from geometry.ccm import DEFAULT_GAP_M, DESIGN_PRESETS, CCMDesign, design_preset

__all__ = ["add_design_arguments", "design_from_args"]


def add_design_arguments(parser: argparse.ArgumentParser) -> None:
    """Add ``--preset`` or the kind and the design parameters (deg, mm)."""
    parser.add_argument("kind", nargs="?", choices=("btscm", "fscm"),
                        help="design kind when not using --preset")
    parser.add_argument("--preset", metavar="P",
                        help=f"a reference design: {', '.join(sorted(DESIGN_PRESETS))}")
    parser.add_argument("--phi-c", type=float, metavar="DEG", help="contact angle φc, deg [35, 145]")
    parser.add_argument("--phi-j", type=float, metavar="DEG", help="joint angle φj, deg [35, 145]")
    parser.add_argument("--theta-a", type=float, metavar="DEG", help="axial rotation ϑa, deg [90, 180] (fscm)")
    parser.add_argument("--rc", type=float, metavar="MM", help="hinge centreline radius Rc, mm [2.5, 4]")
    parser.add_argument("--rt", type=float, metavar="MM", help="hinge radial thickness Rt, mm [2.5, 4]")
    parser.add_argument("--gap", type=float, metavar="MM", help=f"contact gap g, mm (default {DEFAULT_GAP_M * 1e3:g}, fitted to Table 5.4's φsc)")


_PARAMS = ("phi_c", "phi_j", "theta_a", "rc", "rt", "gap")


def design_from_args(args: argparse.Namespace) -> CCMDesign:
    """The design the arguments name; ValueError if they are incomplete or contradictory."""
    given = {p: getattr(args, p, None) for p in _PARAMS}
    preset = getattr(args, "preset", None)
    kind = getattr(args, "kind", None)
    if preset is not None:
        extra = [f"--{p.replace('_', '-')}" for p, v in given.items() if v is not None]
        if kind is not None or extra:
            raise ValueError(f"--preset {preset} cannot be combined with {([kind] if kind else []) + extra}; "
                             "give either a preset or a kind with its parameters")
        return design_preset(preset)
    if kind is None:
        raise ValueError("a design is required: --preset P, or btscm|fscm --phi-c DEG --phi-j DEG "
                         "[--theta-a DEG] --rc MM --rt MM [--gap MM]")
    need = ["phi_c", "phi_j", "rc", "rt"] + (["theta_a"] if kind == "fscm" else [])
    missing = [f"--{p.replace('_', '-')}" for p in need if given[p] is None]
    if missing:
        raise ValueError(f"{kind} needs {', '.join(missing)}")
    if kind == "btscm" and given["theta_a"] is not None and given["theta_a"] != 0.0:
        raise ValueError(f"--theta-a = {given['theta_a']:g} deg is not allowed for a btscm (its axial rotation "
                         "is 0); use fscm for ϑa in [90, 180] deg")
    return CCMDesign.from_deg_mm(kind, given["phi_c"], given["phi_j"], given["rc"], given["rt"],
                                 theta_a_deg=given["theta_a"] if kind == "fscm" else None,
                                 gap_mm=DEFAULT_GAP_M * 1e3 if given["gap"] is None else given["gap"])
