"""Stiffness softening/hardening of the CCM hinge: bending torque ks·(q + κ q³) (CJTorqueTerm c3)."""
from __future__ import annotations

from typing import Mapping

from ..model import CJTorqueTerm, DSNMSetup, ccm_spring_index
from ..params import Parameter
from .base import Effect, register_effect

PARAMS = (Parameter("stiffness_cubic_1_rad2", -15.0, 15.0, 0.0, probe=3.0, label="κ", unit="1/rad²"),)


def ks_of(model) -> float:
    """The CCM joint's bending stiffness kφφ in the built model [N·m/rad]."""
    return float(model.sK[ccm_spring_index(model), 0, 0])


def hook(st: DSNMSetup, v: Mapping[str, float]) -> None:
    kap = float(v.get("stiffness_cubic_1_rad2", 0.0))
    if kap != 0:
        st.add_term(lambda model: CJTorqueTerm.at_ccm(model, c3=ks_of(model) * kap))


EFFECT = register_effect(Effect(
    "stiffness_nonlinearity", "stiffness softening/hardening at large angles",
    "The CCM hinge's bending stiffness changes with angle (geometric stiffening of the curved "
    "beam, or material softening of Delrin beyond ~1 % strain).",
    "CJ bending torque ks·(q + κ q³): κ > 0 hardening, κ < 0 softening (tangent ks(1 + 3κq²)).",
    PARAMS,
    "outboard of the CCM, z, at the largest CJ angles (the open side, near the transitions)",
    dsnm=hook, applies_to=("ccm",), place="the CCM hinge", axis="flapping bending (about x)"))
