"""Driver lag: the spar root follows φD(t − τ)."""
from __future__ import annotations

from dataclasses import replace
from typing import Mapping

from ..model import DSNMSetup
from ..params import Parameter
from .base import Effect, register_effect

PARAMS = (Parameter("driver_lag_s", -0.01, 0.01, 0.0, probe=0.0005, label="τ", unit="s", report_scale=1000.0,
                    report_unit="ms"),)


def hook(st: DSNMSetup, v: Mapping[str, float]) -> None:
    lag = float(v.get("driver_lag_s", 0.0))
    if lag != 0:
        st.driver = replace(st.driver, t0_s=st.driver.t0_s + lag)   # φD(t − τ)


EFFECT = register_effect(Effect(
    "driver_lag", "driver lag",
    "The spar root follows the measured driver arm with a delay (linkage play, a camera/driver "
    "synchronisation offset).",
    "Driver input φD(t − τ) instead of φD(t).",
    PARAMS,
    "all markers in proportion to span, z, largest at mid-stroke (proportional to φ̇D)",
    rivals=("clamp_compliance",), dsnm=hook, place="the driver", axis="flapping (about x)"))
