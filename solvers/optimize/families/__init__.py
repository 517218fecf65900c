"""Problem families (one module a family): evaluators looked up by name, so a study file (JSON) fully
describes a study and any worker (process pool, Dask) can rebuild the
evaluator from ``(family, params)`` without pickling user closures.

Families
--------
``zdt1``            Zitzler–Deb–Thiele ZDT1 (2 objectives, analytic front f2 = 1 − √f1);
                    the test problem for convergence and parallel identity.
``btscm_standin``   (a) BTSCM, **cheap analytic stand-in for the FE model** (see below).
``fscm_standin``    (b) FSCM, the same stand-in with the axial rotation ϑa.
``btscm_fe`` / ``fscm_fe``  (a)/(b) on the real FE (``solvers.fe``) when that package is present.
``dsnm_cj``         (c) CJ stiffness and placement in the wing (DSNM, §4.3, Configurations 1–3).

The stand-in (declared as such in every output: ``standin = 1``) is NOT FE. It is a
rotational-spring model of the half-ring hinge calibrated to the FSCM: curved-beam
compliance c_b = π·Rc/(E·I), I = lw·Rt³/12 about the hinge axis a; the hinge axis lies
in the x–y plane at φj from y and is turned about y by ϑa (SPEC §3); compliance about
the two other axes is c_b/ρ_t; the ACG closes after a hinge rotation
g/(lh·sin φc) and then the hinge is ``contact_factor`` times stiffer. Peak stress is the
curved-beam bending stress M·(Rt/2)/I·(1 + Rt/(4Rc)); mass is Delrin of the block of
length eq. 2.1 minus the hole, the hinge pocket and the gap slot. It reproduces the
trends SPEC §4 lists (thin Rt: larger angles and stress; φj > 90° negative twist in
upstroke; ϑa couples bending to sweep; the gap closes in upstroke for ϑa ∈ [90°,180°]).
"""
from __future__ import annotations

from .base import FAMILIES, Family, evaluate_design, get_family, register_family
from . import zdt1, ccm_standin as _ccm_standin_mod, ccm_fe, dsnm_cj  # noqa: F401,E402  (register)
from ._ccm import ccm_length_m  # noqa: E402
from .ccm_standin import ccm_standin  # noqa: E402

__all__ = ["Family", "FAMILIES", "get_family", "evaluate_design", "register_family", "ccm_length_m",
           "ccm_standin", "M_BLOCK_KG", "YIELD_PA"]


def __getattr__(name: str):
    """M_BLOCK_KG, YIELD_PA and the other CCM constants, from geometry.ccm / solvers.fe.material."""
    from . import _ccm
    if name in _ccm.CONSTANTS:
        return _ccm.constant(name)
    raise AttributeError(name)
