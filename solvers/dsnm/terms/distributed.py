"""Distributed forces on a link, linear and quadratic in the local velocity, per link axis
(issue 16 item 3: "for every link, distributed forces linear and quadratic in the local velocity,
per direction").

At stations s along the link's spar axis (midpoint rule over [s0, s1]), with u the station's
velocity in link axes (x forward/in-plane, y along the spar, z = x × y), the force per unit length
on axis d is ``f_d = −(lin_d u_d + quad_d |u_d| u_d)`` (lin in N·s/m², quad in N·s²/m³); station
forces act at the station (moment about the CM included). Compiled rows:
``KernelTerms.dist_link/dist_data``.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np

from .base import KernelTerms

__all__ = ["DistributedForceTerm"]


def _vec3(name: str, x) -> np.ndarray:
    a = np.asarray(x, float).reshape(-1)
    if a.size == 1:
        a = np.repeat(a, 3)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} = {x!r} must be finite: one value or three (link axes x, y, z)")
    return a


@dataclass
class DistributedForceTerm:
    """Per-direction linear/quadratic velocity forces at stations of one or more links (SI)."""

    link_index: np.ndarray   # (ns,)
    data: np.ndarray         # (ns, 9): arm (3, link axes, m), lin·ds (3, N·s/m), quad·ds (3, N·s²/m²)
    nb: int

    @classmethod
    def for_links(cls, model, links: Sequence[int], *, linear=(0.0, 0.0, 0.0), quadratic=(0.0, 0.0, 0.0),
                  stations_per_link: int = 4) -> "DistributedForceTerm":
        """The law on ``links`` (``Model.links`` indices); linear (N·s/m²) and quadratic (N·s²/m³)
        coefficients per unit length along link axes x, y, z (one value = all three)."""
        lin = _vec3("linear", linear)
        quad = _vec3("quadratic", quadratic)
        if int(stations_per_link) != stations_per_link or stations_per_link < 1:
            raise ValueError(f"stations_per_link = {stations_per_link!r} must be an integer ≥ 1")
        li, rows = [], []
        for k in links:
            if int(k) != k or not 0 <= k < model.nb:
                raise ValueError(f"link = {k!r} must be an index of model.links in [0, {model.nb - 1}]")
            L = model.links[k]
            length = L.s1_m - L.s0_m
            if length <= 0:
                continue
            h = length / stations_per_link
            for q in range(stations_per_link):
                s = L.s0_m + (q + 0.5) * h
                li.append(int(k))
                rows.append(np.r_[0.0, s - L.cm_station_m, 0.0, lin * h, quad * h])
        return cls(np.array(li, dtype=np.int64), np.array(rows, float).reshape(-1, 9), model.nb)

    @classmethod
    def for_spar(cls, model, spar: str = "les", **kw) -> "DistributedForceTerm":
        """The law on every link of a spar ("les" or "ds")."""
        links = [k for k, L in enumerate(model.links) if L.spar == spar]
        if not links:
            raise ValueError(f"spar = {spar!r}: the model has no links on it (have "
                             f"{sorted({L.spar for L in model.links})})")
        return cls.for_links(model, links, **kw)

    def kernel_terms(self) -> KernelTerms:
        return replace(KernelTerms.empty(), dist_link=self.link_index.astype(np.int64), dist_data=self.data.copy())

    def __call__(self, t, r, A, v, w, q, qd):
        if self.link_index.size == 0:
            return None
        k = self.link_index
        arm = np.einsum("nij,nj->ni", A[k], self.data[:, 0:3])
        vel = v[k] + np.cross(w[k], arm)
        u = np.einsum("nji,nj->ni", A[k], vel)                    # link axes
        fl = -(self.data[:, 3:6] * u + self.data[:, 6:9] * np.abs(u) * u)
        f = np.einsum("nij,nj->ni", A[k], fl)
        F = np.zeros((self.nb, 3))
        T = np.zeros((self.nb, 3))
        np.add.at(F, k, f)
        np.add.at(T, k, np.cross(arm, f))
        return F, T


