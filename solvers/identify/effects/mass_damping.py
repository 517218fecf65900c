"""Mass-proportional (Rayleigh) damping on absolute velocities: generalised force −α·M·u̇."""
from __future__ import annotations

from typing import Mapping

from ..model import DSNMSetup, MassDampingTerm
from ..params import Parameter
from .base import Effect, register_effect

PARAMS = (Parameter("mass_damping_1_s", 0.0, 60.0, 0.0, probe=2.0, label="α", unit="1/s"),)


def hook(st: DSNMSetup, v: Mapping[str, float]) -> None:
    a = float(v.get("mass_damping_1_s", 0.0))
    if a > 0:
        st.add_term(lambda model: MassDampingTerm.for_model(model, a))


EFFECT = register_effect(Effect(
    "mass_damping", "mass-proportional damping",
    "Losses proportional to the moving mass and its absolute velocity (the Rayleigh mass term the "
    "CJ formulation left out, §3.7: air pumping by the collars, rig losses).",
    "Generalised force −α·M·u̇ (Rayleigh mass term on absolute velocities).",
    PARAMS,
    "all markers in proportion to mass and velocity, z, at mid-stroke, linear in velocity",
    rivals=("aero_drag",), dsnm=hook, place="every link", axis="all directions"))
