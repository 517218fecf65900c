"""Coulomb friction in the CCM hinge: torque Tf·tanh(q̇/0.2 rad/s) (CJTorqueTerm tf)."""
from __future__ import annotations

from typing import Mapping

from ..model import CJTorqueTerm, DSNMSetup
from ..params import Parameter
from .base import Effect, register_effect

PARAMS = (Parameter("friction_nm", 0.0, 0.1, 0.0, probe=0.005, label="Tf", unit="N·m"),)


def hook(st: DSNMSetup, v: Mapping[str, float]) -> None:
    tf = float(v.get("friction_nm", 0.0))
    if tf > 0:
        st.add_term(lambda model: CJTorqueTerm.at_ccm(model, tf=tf, v0=0.2))


EFFECT = register_effect(Effect(
    "joint_friction", "joint friction in the CCM",
    "Sliding between the contact faces or in the collars dissipates a constant torque whenever "
    "the hinge moves.",
    "Coulomb torque Tf·tanh(q̇/0.2 rad/s) at the CJ.",
    PARAMS,
    "outboard of the CCM, z, a step at every reversal of the CJ rate (near the transitions)",
    rivals=("mass_damping",), dsnm=hook, applies_to=("ccm",), place="the CCM hinge",
    axis="flapping bending (about x)"))
