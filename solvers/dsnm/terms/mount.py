"""Mount / clamp compliance: a compliant joint at the spar root (SPEC §11 effect "clamp_compliance").

Not a load term but a layout change: a "root" :class:`~geometry.wing.CJPlacement` at
:data:`CLAMP_STATION_M`, so the DSNM gets one more spring joint (its three rotational directions:
bending φ, twist θ, sweep ψ, each with its own stiffness, damping β·K and the joint piece's mass)
and its springs, contact and damping run in the compiled kernel like every CJ. With 3R joints the
flexible spar starts after it. Translational mount directions need a mount body with its own
degrees of freedom (a model change, not available here; docs/decisions.md).
"""
from __future__ import annotations

import numpy as np

from geometry.validate import check_positive, check_range

__all__ = ["CLAMP_STATION_M", "clamp_placement", "mount_placement"]

#: station of the clamp's compliant joint (m from the wing root); inboard of every compared marker.
#: Not closer: the driven root piece inboard of it would be a 0.06 g link (at 4 mm) whose tiny
#: inertia makes every run 4× dearer for nothing the markers can see.
CLAMP_STATION_M = 0.010


def mount_placement(layout, k_bend_nm_per_rad: float, *, k_twist_nm_per_rad: float | None = None,
                    k_sweep_nm_per_rad: float | None = None, beta_s: float = 0.0014, mass_kg: float = 0.0,
                    station_m: float = CLAMP_STATION_M, name: str = "clamp"):
    """A compliant mount joint at ``station_m``: rotational stiffness per direction (N·m/rad; twist and
    sweep default to 10× bending, as for a planar spine), stiffness-proportional damping βs (s), the
    joint piece's mass (kg, 2 mm long), no contact; a "root" placement."""
    from geometry.joint import CompliantJoint, ks_matrix
    from geometry.wing import CJPlacement

    kb = check_positive("k_bend_nm_per_rad", k_bend_nm_per_rad, "N·m/rad")
    kt = 10 * kb if k_twist_nm_per_rad is None else check_positive("k_twist_nm_per_rad", k_twist_nm_per_rad, "N·m/rad")
    ksw = 10 * kb if k_sweep_nm_per_rad is None else check_positive("k_sweep_nm_per_rad", k_sweep_nm_per_rad,
                                                                     "N·m/rad")
    check_positive("beta_s", beta_s, "s", allow_zero=True)
    check_positive("mass_kg", mass_kg, "kg", allow_zero=True)
    check_range("station_m", station_m, 1e-3, 0.5 * layout.les_reach_m, "m")
    cj = CompliantJoint(ks_matrix(kb, kt, ksw), np.zeros((3, 3)), -1.0, float(beta_s), float(mass_kg), 0.002, None,
                        name)
    return CJPlacement("les", station_m / layout.les_reach_m, cj, kind="root")


def clamp_placement(layout, compliance_rad_per_nm: float, beta_s: float):
    """A compliant joint for the clamp: bending stiffness 1/c at :data:`CLAMP_STATION_M`, twist and
    sweep 10× stiffer (as for a planar spine), no contact, damping βs (the spar's), no mass; a "root"
    placement, so with 3R joints the flexible spar starts after it (no 3R chain in the clamp)."""
    c = check_range("clamp_compliance_rad_per_nm", compliance_rad_per_nm, 1e-5, 1.0, "rad/(N·m)")
    return mount_placement(layout, 1.0 / c, beta_s=float(beta_s))
