"""Model calibration against recordings (dissertation §3.6.4–3.7, eq. 3.32–3.34; SPEC §7).

Public API (stable; the discrepancy room builds on it):

* :class:`ParamSpec`, :class:`ModelCycle`, :class:`FitReport`
* :func:`calibrate(ca, model, specs, ...)` — pymoo GA then a local polish
* :func:`evaluate(ca, model, params)` — score one parameter set
* :func:`rmse_eq334(diff, Y, mask)` — the error measure
* :func:`calibrate_dsnm(layout, ca, specs, ...)` — DSNM calibration with the driver re-corrected
  at the tuned parameters (the recommended entry point for recordings)
* :func:`dsnm_model(layout, ca, ...)`, :func:`simulate_cycle`, :func:`default_param_specs`
* :mod:`solvers.calibrate.synthetic` — synthetic recordings with known truth
"""
from .fit import PHASE_SEGMENTS, FitReport, ModelCycle, ParamSpec, calibrate, evaluate, rmse_eq334
from .dsnm_model import (DSNM_TUNABLE, calibrate_dsnm, corrected_driver, default_param_specs, dsnm_model,
                         simulate_cycle)

__all__ = ["PHASE_SEGMENTS", "FitReport", "ModelCycle", "ParamSpec", "calibrate", "evaluate", "rmse_eq334",
           "DSNM_TUNABLE", "calibrate_dsnm", "corrected_driver", "default_param_specs", "dsnm_model", "simulate_cycle"]
