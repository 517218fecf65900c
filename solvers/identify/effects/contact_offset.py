"""Contact-angle (neutral) offset of the CCM: the CJ law evaluated on q − q0."""
from __future__ import annotations

import math
from typing import Mapping

from ..model import CJTorqueTerm, DSNMSetup
from ..params import Parameter
from .base import DEG, Effect, register_effect
from .stiffness import ks_of

PARAMS = (Parameter("neutral_offset_rad", -0.15, 0.15, 0.0, probe=math.radians(1.0), label="q0", unit="rad",
                    report_scale=DEG, report_unit="°"),)


def hook(st: DSNMSetup, v: Mapping[str, float]) -> None:
    q0 = float(v.get("neutral_offset_rad", 0.0))
    if q0 == 0:
        return
    psc = float(st.params.get("cj0.phi_sc", st.layout.placements[0].cj.phi_sc_rad))
    new = psc + q0
    if new == 0 or math.copysign(1.0, new) != math.copysign(1.0, psc):
        new = math.copysign(1e-3, psc)
    st.params["cj0.phi_sc"] = new           # the gap closes at q0 + φsc
    st.add_term(lambda model: CJTorqueTerm.at_ccm(model, c0=-ks_of(model) * q0))   # ks(q − q0) = ks q − ks q0


EFFECT = register_effect(Effect(
    "contact_angle_offset", "contact-angle (neutral) offset",
    "The CCM was made or seated with a residual bend, so its unloaded angle is not zero and the "
    "contact gap closes at an angle shifted by the same amount.",
    "CJ law evaluated on q − q0: ks(q − q0) + u((q − q0)/φsc − 1)·ka·ks·(q − q0 − φsc).",
    PARAMS,
    "outboard of the CCM, z, a shift through the whole cycle that grows with distance from the CCM",
    dsnm=hook, applies_to=("ccm",), place="the CCM hinge", axis="flapping bending (about x)"))
