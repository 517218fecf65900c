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

The stand-ins are NOT FE (declared as such in every output: ``standin = 1``); their model is
described in ``ccm_standin``.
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
