"""Base/clamp (mount) compliance: a compliant joint 10 mm from the wing root, between the driven root
piece and the spar (a "root" placement, so the 3R spar starts after it)."""
from __future__ import annotations

from dataclasses import replace
from typing import Mapping

import numpy as np

from geometry.validate import check_range
from solvers.dsnm.terms import CLAMP_STATION_M, mount_placement  # noqa: F401  (the mount joint is DSNM physics)

from ..model import DSNMSetup
from ..params import Parameter
from .base import Effect, register_effect

#: the mount's rotational axes: index in the joint angles q = (φ, θ, ψ) and a mechanic's name
MOUNT_AXES = {0: "flapping (about x)", 1: "twist (about the spar, y)", 2: "sweep (about z)"}

PARAMS = (Parameter("clamp_compliance_rad_per_nm", 1e-3, 0.2, 0.0, probe=0.01, label="c", unit="rad/(N·m)",
                    nominal_in_bounds=False),)


def add_mount_joint(st: DSNMSetup, c: float, axis: int = 0, other_ratio: float = 10.0) -> None:
    """Put a compliant mount joint into the setup: stiffness 1/c about ``axis`` (0 φ flapping, 1 θ twist,
    2 ψ sweep), the other two ``other_ratio``× stiffer, damping βs (``solvers.dsnm.terms.mount_placement``)."""
    check_range("clamp_compliance_rad_per_nm", c, 1e-5, 1.0, "rad/(N·m)")
    if axis not in MOUNT_AXES:
        raise ValueError(f"axis = {axis!r}; allowed: {sorted(MOUNT_AXES)} (φ, θ, ψ)")
    k = np.full(3, other_ratio / c)
    k[axis] = 1.0 / c
    pl = mount_placement(st.layout, float(k[0]), k_twist_nm_per_rad=float(k[1]), k_sweep_nm_per_rad=float(k[2]),
                         beta_s=st.beta_s)
    st.layout = replace(st.layout, placements=tuple(st.layout.placements) + (pl,))


def hook(st: DSNMSetup, v: Mapping[str, float]) -> None:
    c = float(v.get("clamp_compliance_rad_per_nm", 0.0))
    if c > 0:
        add_mount_joint(st, c)


EFFECT = register_effect(Effect(
    "clamp_compliance", "base/clamp compliance",
    "The spar root turns in its clamp (or the clamp itself bends) under the root moment, so the "
    "spar does not follow the driver arm exactly.",
    "A compliant joint in the DSNM 10 mm from the wing root, between the driven root piece and the "
    "spar: bending torque (θ0 − φD)/c + βs(θ̇0 − φ̇D)/c (twist and sweep 10× stiffer, no contact).",
    PARAMS,
    "all markers in proportion to span, z, largest at the stroke transitions (root moment peaks)",
    rivals=("driver_lag",), dsnm=hook, place="the mount (clamp at the wing root)", axis=MOUNT_AXES[0]))
