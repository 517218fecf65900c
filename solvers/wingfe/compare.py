"""Wing FE vs DSNM on the same layout (dissertation Table 6.3 style).

Both models run the same WingLayout for the same number of cycles from the
same start; the comparison uses the last cycle on the common fixed output grid
(both sample every cycle from phase A). Marker differences are RMS over the
cycle of the 3-D distance, in % of the half span (eq. 3.34 form).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from geometry.wing import WingLayout
from solvers.progress import Progress
from .wing import WingFEOptions, WingFEResult, simulate

__all__ = ["ModelComparison", "compare_with_dsnm", "marker_rmse_pct"]


@dataclass(frozen=True)
class ModelComparison:
    """Table 6.3-like comparison. rmse in % of the half span, angles in degrees,
    times in seconds; ``speed_ratio`` = DSNM seconds / wing-FE seconds."""

    tip_marker_rmse_pct: float
    markers_rmse_pct: float
    cj_bending_rmse_deg: float | None
    objectives_fe: dict
    objectives_dsnm: dict
    seconds_fe: float
    seconds_dsnm: float
    tip_label: str
    note: str = ""

    @property
    def speed_ratio(self) -> float:
        return self.seconds_dsnm / self.seconds_fe

    def to_dict(self) -> dict:
        return {"tip_marker_rmse_pct": self.tip_marker_rmse_pct, "markers_rmse_pct": self.markers_rmse_pct,
                "cj_bending_rmse_deg": self.cj_bending_rmse_deg, "objectives_fe": self.objectives_fe,
                "objectives_dsnm": self.objectives_dsnm, "seconds_fe": self.seconds_fe,
                "seconds_dsnm": self.seconds_dsnm, "speed_ratio": self.speed_ratio, "tip_label": self.tip_label,
                "note": self.note}


def marker_rmse_pct(a: np.ndarray, b: np.ndarray, half_span_m: float) -> float:
    """RMS over samples of |a − b| (arrays (..., 3), m) in % of the half span."""
    return float(100.0 * np.sqrt(np.mean(np.sum((a - b) ** 2, axis=-1))) / half_span_m)


def compare_with_dsnm(layout: WingLayout, cycles: int = 6, options: WingFEOptions | None = None,
                      fe_result: WingFEResult | None = None, progress: Progress | None = None) -> ModelComparison:
    """Run the DSNM (3R spar joints, CJs) and the wing FE on ``layout`` and compare the last cycle."""
    from solvers.dsnm import simulate as dsnm_simulate

    opt = options or WingFEOptions()
    if fe_result is None:
        fe_result = simulate(layout, cycles=cycles, options=opt, progress=progress)
    t0 = time.perf_counter()
    d = dsnm_simulate(layout, cycles=cycles, beta_s=opt.beta_s, samples_per_cycle=opt.samples_per_cycle)
    secs_d = time.perf_counter() - t0
    sl_d = d.cycle_slice(-1)
    sl_f = fe_result.cycle_slice(-1)
    dm = d.marker_positions()
    labels = [lab for lab, _ in layout.markers]
    if not labels:
        raise ValueError("the layout has no markers to compare")
    tip = max(layout.markers, key=lambda m: m[1])[0]
    R = layout.half_span_m
    tip_rmse = marker_rmse_pct(dm[tip][sl_d], fe_result.markers_m[tip][sl_f], R)
    allm = marker_rmse_pct(np.stack([dm[k][sl_d] for k in labels]),
                           np.stack([fe_result.markers_m[k][sl_f] for k in labels]), R)
    cj_rmse = None
    kinds = list(d.spring_kinds)
    if "cj" in kinds and fe_result.joint_angles_rad.shape[1]:
        k = kinds.index("cj")
        qa = d.q_rad[sl_d, k, 0]
        qb = fe_result.joint_angles_rad[sl_f, 0, 0]
        cj_rmse = math.degrees(float(np.sqrt(np.mean((qa - qb) ** 2))))
    note = ("full wing: the DSNM includes the diagonal spar and its collar; the wing FE models the LES only"
            if layout.kind == "full" and opt.ds == "none" else "")
    return ModelComparison(tip_rmse, allm, cj_rmse, dict(fe_result.objectives), dict(d.objectives()),
                           fe_result.seconds, secs_d, tip, note)
