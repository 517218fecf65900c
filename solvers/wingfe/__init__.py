"""Dynamic finite element model of the wing structure (dissertation Ch. 6).

Public API::

    from solvers.wingfe import simulate, build_wing, WingFEOptions, compare_with_dsnm, sensitivity
    r = simulate(layout_preset("csa-40"), cycles=6)      # WingFEResult
    r.objectives            # f1–f4 of eq. 4.5 (deg, % of half span), as the DSNM's
    r.markers_m["S500"]     # (nt, 3) marker positions (m), any LES station via model.point
    c = compare_with_dsnm(layout, cycles=6)               # Table 6.3-like
    table = sensitivity(make_layout, base, perturbations, cycles=6)   # eq. 6.1
    t68 = fscm474a_table68(CJCache("cjs.json"))            # Table 6.8: geometry → CCM FE → CJ → wing FE

Building blocks: co-rotational Euler–Bernoulli beams (:mod:`.beam`), the CCM
joint super-element with the CJ law or FE curves (:mod:`.joint`), the assembled
:class:`~.model.Structure`, generalised-α with adaptive steps (:mod:`.integrate`).
"""
from .beam import BeamSection, circular_section
from .compare import ModelComparison, compare_with_dsnm, marker_rmse_pct
from .integrate import GenAlpha, integrate, solve_static
from .joint import BilinearLaw, CurveLaw
from .model import Structure
from .sensitivity import CJCache, Perturbation, SensitivityTable, fscm474a_table68, fscm_maker, sensitivity
from .wing import (DEFAULT_BETA_S, WingFEModel, WingFEOptions, WingFEResult, build_wing, objectives_eq45,
                   simulate)

__all__ = ["BeamSection", "circular_section", "ModelComparison", "compare_with_dsnm", "marker_rmse_pct",
           "GenAlpha", "integrate", "solve_static", "BilinearLaw", "CurveLaw", "Structure", "DEFAULT_BETA_S",
           "WingFEModel", "WingFEOptions", "WingFEResult", "build_wing", "objectives_eq45", "simulate", "Perturbation", "SensitivityTable", "fscm_maker", "sensitivity", "CJCache", "fscm474a_table68"]
