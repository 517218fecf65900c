"""Recordings and kinematics (SPEC §7, §10; dissertation §3.6–3.7, §5.6–5.7, App. D).

Public API (stable; the discrepancy and app rooms build on it):

* :class:`Recording`, :func:`read_recording` (``.c3d`` / Nexus CSV / long CSV),
  :func:`write_c3d`, :func:`write_long_csv`, :func:`write_nexus_csv`
* :class:`Rig`, :func:`read_rig`, :func:`parse_rig`, :data:`RIG_SCHEMA`
* :func:`cycle_average` / :func:`cycle_average_for_rig` → :class:`CycleAverage`
  (frequency, periods, τ grid at 800 Hz, averaged markers, Fourier driver
  :class:`FourierSeries` with derivatives, CCM angle, phases A–D, noise floor)
* :mod:`solvers.kinematics.freeflight` — attitude, tether test, advance ratios,
  5-point derivative, uncertainties, pitch-agility terms C3 + C4.
"""
from .recording import (Recording, read_c3d, read_long_csv, read_nexus_csv, read_recording, write_c3d,
                        write_long_csv, write_nexus_csv)
from .rig import RIG_SCHEMA, Rig, RigCCM, parse_rig, read_rig, spar_marker_distance, write_rig
from .cycles import (PHASES, CycleAverage, FourierSeries, ccm_angle, ccm_marker_pairs, cycle_average,
                     cycle_average_for_rig, driver_angle, fourier_fit, line_angle, mid_upstroke_crossings,
                     trapezoid_weights)

__all__ = [
    "Recording", "read_recording", "read_c3d", "read_long_csv", "read_nexus_csv", "write_c3d",
    "write_long_csv", "write_nexus_csv", "RIG_SCHEMA", "Rig", "RigCCM", "parse_rig", "read_rig",
    "spar_marker_distance", "write_rig", "PHASES", "CycleAverage", "FourierSeries", "ccm_angle",
    "ccm_marker_pairs", "cycle_average", "cycle_average_for_rig", "driver_angle", "fourier_fit",
    "line_angle", "mid_upstroke_crossings", "trapezoid_weights",
]
