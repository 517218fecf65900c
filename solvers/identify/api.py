"""The two entry points of identification, called by the CLI (``workbench fit`` / ``workbench diagnose``)
and by the app alike: :func:`fit` (calibration: GA + polish on the cycle average, eq. 3.34) and
:func:`diagnose` (which physics the calibrated model misses: least squares + BIC on the cycle samples).
Both take a kinematics ``Recording`` (or a :class:`CycleRecording`) and a parsed ``rig/1`` ``Rig``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from geometry.validate import check_range
from solvers.progress import Progress

from .calibrate import FitReport
from .diagnosis import Diagnosis, diagnose
from .recording import CycleRecording

__all__ = ["fit", "diagnose", "Fit", "DISPLAY_UNITS"]

#: display units of the calibration parameters (name → (unit, factor from SI))
DISPLAY_UNITS = {"Es": ("Pa", 1.0), "beta_s": ("s", 1.0), "ks": ("N·m/rad", 1.0), "ka": ("", 1.0),
                 "phi_sc": ("deg", math.degrees(1.0)), "beta_c": ("s", 1.0)}


@dataclass(frozen=True, eq=False)
class Fit:
    """A calibration: the :class:`FitReport`, the cycle-average view it was fitted on, and the
    recording's name. :meth:`summary` is the SPEC §9 ``fit`` JSON (plus detail)."""

    report: FitReport
    average: object
    recording_name: str = ""

    def summary(self) -> dict:
        out = self.report.summary()
        out["params_display"] = {k: {"value": v * DISPLAY_UNITS.get(k, ("", 1.0))[1],
                                     "unit": DISPLAY_UNITS.get(k, ("", 1.0))[0]} for k, v in self.report.params.items()}
        out["frequency_hz"] = self.average.frequency_hz
        out["recording"] = self.recording_name
        return out


def fit(recording, rig, *, params: Sequence[str] | None = None, pop: int = 12, generations: int = 6,
        polish: int = 40, seed: int = 0, rigid: bool = False, max_cycles: int = 10,
        driver_correction: bool = True, driver_rounds: int = 1, name: str = "",
        progress: Progress | None = None) -> Fit:
    """Calibrate the rig's DSNM to ``recording`` (SPEC §7): the cycle average (§3.7.1), the DSNM driven
    by the recording's own Fourier driver (corrected for spar bending inboard of the driver markers),
    ``params`` (default: Es, beta_s without a CCM; ks, ka, phi_sc, beta_c with one) tuned by GA
    (``pop`` × ``generations``) + least-squares polish (≤ ``polish`` model runs) on eq. 3.34.
    ``rigid``: no 3R joints; ``max_cycles``: DSNM cycles per GA run to reach steady state;
    ``name``: the recording's name for the report (default: its source)."""
    from geometry.wing import layout_from_rig

    from .dsnm_model import calibrate_dsnm, default_param_specs

    cr = recording if isinstance(recording, CycleRecording) else CycleRecording(recording, rig)
    rig = cr.rig
    check_range("pop", pop, 4, 1000)
    check_range("generations", generations, 1, 1000)
    check_range("polish", polish, 0, 10000)
    check_range("max_cycles", max_cycles, 3, 200)
    rounds = int(check_range("driver_rounds", driver_rounds, 1, 10))
    ca = cr.average
    specs = default_param_specs(rig, None if not params else list(params))
    layout = layout_from_rig(rig.to_dict())
    fixed = {}
    if rig.spar_beta_s is not None and "beta_s" not in [s.name for s in specs]:
        fixed["beta_s"] = rig.spar_beta_s          # the rig's spar damping, when it is not being tuned
    rep = calibrate_dsnm(layout, ca, specs, fixed=fixed, spar_flex=not rigid, max_cycles=int(max_cycles),
                         correct_driver=bool(driver_correction), driver_rounds=rounds if polish > 0 else 1,
                         pop_size=int(pop), generations=int(generations), polish=polish > 0,
                         polish_evals=int(polish), seed=int(seed), progress=progress)
    return Fit(rep, ca, name or str(getattr(cr.recording, "source", "")))
