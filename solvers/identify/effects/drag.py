"""Aerodynamic drag on the spar: blade elements dF = −½ ρ Cd d |vn| vn ds (the DSNM's SparDragTerm)."""
from __future__ import annotations

from typing import Mapping

from ..model import DSNMSetup, SparDragTerm
from ..params import Parameter
from .base import Effect, register_effect

PARAMS = (Parameter("drag_cd", 0.0, 8.0, 0.0, probe=1.2, label="Cd", unit=""),)


def hook(st: DSNMSetup, v: Mapping[str, float]) -> None:
    cd = float(v.get("drag_cd", 0.0))
    if cd > 0:
        st.add_term(lambda model: SparDragTerm.for_model(model, cd))


EFFECT = register_effect(Effect(
    "aero_drag", "aerodynamic drag on the spar",
    "Air resists the spar's motion normal to its axis; the force grows with the square of the "
    "local normal velocity, so it is largest at the tip at mid-stroke and vanishes at the transitions.",
    "Blade elements on every spar segment: dF = −½ ρ Cd d |vn| vn ds along the segment normal "
    "(4 stations per link), summed into the generalised forces.",
    PARAMS,
    "outboard markers, z, at mid-stroke (A, C), a phase lag that grows with |velocity|·velocity",
    rivals=("mass_damping", "joint_friction"), dsnm=hook,
    place="along the whole spar", axis="normal to the spar (flapping, z)"))
