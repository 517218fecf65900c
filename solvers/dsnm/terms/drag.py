"""Blade-element drag on the spar rod (an aerodynamic load term; SPEC §11 effect "aero_drag").

dF = −½ ρ Cd d |vn| vn ds, vn the velocity component normal to the spar axis (link local y), stations
on the spar rod only (CCM blocks excluded), forces summed to each link's centre of mass with their
moments. Compiled rows: ``KernelTerms.drag_link/drag_data``.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from geometry.validate import check_positive, check_range

from .base import KernelTerms

__all__ = ["SparDragTerm"]


@dataclass
class SparDragTerm:
    """Aerodynamic drag on spar segments for a DSNM :class:`~solvers.dsnm.Model` (SI units).

    cd: drag coefficient (normal flow); air_density_kg_m3; stations_per_link: blade elements per link
    (midpoint rule). Build with :meth:`for_model`; the DSNM evaluates :meth:`kernel_terms`, calling the
    term is the numpy reference.
    """

    link_index: np.ndarray   # (ns,) link of each station
    arm_local: np.ndarray    # (ns, 3) station relative to its link CM, link axes (m)
    axis_local: np.ndarray   # (ns, 3) spar axis (link local y)
    area_m2: np.ndarray      # (ns,) diameter × element length (m²)
    cd: float
    air_density_kg_m3: float
    nb: int

    @classmethod
    def for_model(cls, model, cd: float, *, air_density_kg_m3: float = 1.2, stations_per_link: int = 4,
                  spars: tuple[str, ...] = ("les",)) -> "SparDragTerm":
        check_range("cd", cd, 0.0, 20.0)
        check_positive("air_density_kg_m3", air_density_kg_m3, "kg/m³")
        if int(stations_per_link) != stations_per_link or stations_per_link < 1:
            raise ValueError(f"stations_per_link = {stations_per_link!r} must be an integer ≥ 1")
        lay = model.layout
        blocks = {}
        for pl in lay.placements:
            spar = lay.les if pl.spar == "les" else lay.ds
            c = pl.center_frac * spar.length_m
            blocks.setdefault(pl.spar, []).append((c - pl.cj.length_m / 2, c + pl.cj.length_m / 2))
        li, arm, ax, area = [], [], [], []
        for k, link in enumerate(model.links):
            if link.spar not in spars:
                continue
            spar = lay.les if link.spar == "les" else lay.ds
            pieces = [(link.s0_m, link.s1_m)]
            for a, b in blocks.get(link.spar, []):
                nxt = []
                for lo, hi in pieces:
                    if b <= lo or a >= hi:
                        nxt.append((lo, hi))
                        continue
                    if a > lo:
                        nxt.append((lo, a))
                    if b < hi:
                        nxt.append((b, hi))
                pieces = nxt
            for lo, hi in pieces:
                h = (hi - lo) / stations_per_link
                for q in range(stations_per_link):
                    s = lo + (q + 0.5) * h
                    li.append(k)
                    arm.append((0.0, s - link.cm_station_m, 0.0))
                    ax.append((0.0, 1.0, 0.0))
                    area.append(spar.diameter_m * h)
        return cls(np.array(li, dtype=int), np.array(arm, float).reshape(-1, 3), np.array(ax, float).reshape(-1, 3),
                   np.array(area, float), float(cd), float(air_density_kg_m3), model.nb)

    def kernel_terms(self) -> KernelTerms:
        """The same law for the compiled kernel (:class:`KernelTerms`)."""
        c = 0.5 * self.air_density_kg_m3 * self.cd * self.area_m2
        data = np.concatenate([self.arm_local, self.axis_local, c[:, None]], axis=1).reshape(-1, 7)
        return replace(KernelTerms.empty(), drag_link=self.link_index.astype(np.int64), drag_data=data)

    def __call__(self, t, r, A, v, w, q, qd):
        """The reference (numpy) evaluation; the DSNM uses :meth:`kernel_terms`."""
        if self.cd == 0.0 or self.link_index.size == 0:
            return None
        k = self.link_index
        arm = np.einsum("nij,nj->ni", A[k], self.arm_local)
        e = np.einsum("nij,nj->ni", A[k], self.axis_local)
        vel = v[k] + np.cross(w[k], arm)
        vn = vel - np.sum(vel * e, axis=1)[:, None] * e
        speed = np.linalg.norm(vn, axis=1)
        f = -0.5 * self.air_density_kg_m3 * self.cd * (self.area_m2 * speed)[:, None] * vn
        F = np.zeros((self.nb, 3))
        T = np.zeros((self.nb, 3))
        np.add.at(F, k, f)
        np.add.at(T, k, np.cross(arm, f))
        return F, T
