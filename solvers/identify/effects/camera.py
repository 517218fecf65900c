"""Camera-frame misalignment: recorded markers = R_y(β)·R_z(γ)·model markers (no dynamics).

Declared tolerance (:attr:`Parameter.tolerance`): 0.05° about each axis — what a benchtop's camera
calibration (a wand and an L-frame laid on the rig) is trusted to; a fitted misalignment inside it is
not of interest (:class:`solvers.identify.select.SmallestEffect`, issue 16).
"""
from __future__ import annotations

import math
from typing import Mapping

import numpy as np

from ..params import Parameter
from .base import DEG, Effect, register_effect

#: the camera alignment a benchtop is set up to (rad, each axis)
ALIGNMENT_TOLERANCE_RAD = math.radians(0.05)

PARAMS = (Parameter("camera_yaw_rad", -0.2, 0.2, 0.0, probe=math.radians(0.5), label="γ (about z)", unit="rad",
                    report_scale=DEG, report_unit="°", tolerance=ALIGNMENT_TOLERANCE_RAD),
          Parameter("camera_pitch_rad", -0.2, 0.2, 0.0, probe=math.radians(0.5), label="β (about y)", unit="rad",
                    report_scale=DEG, report_unit="°", tolerance=ALIGNMENT_TOLERANCE_RAD))


def output(markers: np.ndarray, v: Mapping[str, float]) -> np.ndarray:
    g, b = float(v.get("camera_yaw_rad", 0.0)), float(v.get("camera_pitch_rad", 0.0))
    if g == 0 and b == 0:
        return markers
    cg, sg, cb, sb = math.cos(g), math.sin(g), math.cos(b), math.sin(b)
    R = np.array([[cb, 0, sb], [0, 1.0, 0], [-sb, 0, cb]]) @ np.array([[cg, -sg, 0], [sg, cg, 0], [0, 0, 1.0]])
    return markers @ R.T


EFFECT = register_effect(Effect(
    "camera_misalignment", "camera-frame misalignment",
    "The motion-capture frame is rotated relative to the rig: its x axis is not normal to the "
    "flapping plane.",
    "Recorded markers = R_y(β)·R_z(γ)·model markers (no change to the dynamics).",
    PARAMS,
    "x axis only, in proportion to span (yaw) or to the flapping z (pitch), through the whole cycle",
    output=output, needs_simulation=False, place="the camera frame", axis="yaw (about z) and pitch (about y)"))
