"""Distributed forces on a link, linear and quadratic in the local velocity, per link axis
(issue 16 item 3: "for every link, distributed forces linear and quadratic in the local velocity,
per direction").

At stations s along the link's spar axis (midpoint rule over [s0, s1]), with u the station's
velocity in link axes (x forward/in-plane, y along the spar, z = x × y), the force per unit length
on axis i is ``f_i = −Σ_j (L_ij u_j + Q_ij |u_j| u_j)`` (L in N·s/m², Q in N·s²/m³). Diagonal L, Q:
a force along each direction resisting the velocity along it (drag-like); an off-diagonal entry is
a force along one axis from the velocity along another — ``Q_xz``: a force along x from the
flapping velocity u_z, lift-like (normal to the velocity and the spar). Station forces act at the
station (moment about the CM included). Compiled rows: ``KernelTerms.dist_link/dist_data``.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np

from .base import KernelTerms

__all__ = ["DistributedForceTerm"]


def _mat3(name: str, x) -> np.ndarray:
    """A coefficient as the 3×3 matrix of the law: one value (all three directions), three (the
    diagonal, link axes x, y, z) or a 3×3 matrix (row: force axis, column: velocity axis)."""
    a = np.asarray(x, float)
    if a.shape == (3, 3) and np.all(np.isfinite(a)):
        return a.copy()
    a = a.reshape(-1)
    if a.size == 1:
        a = np.repeat(a, 3)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} = {x!r} must be finite: one value, three (link axes x, y, z) or a 3×3 matrix "
                         "(row: force axis, column: velocity axis)")
    return np.diag(a)


@dataclass
class DistributedForceTerm:
    """Per-direction linear/quadratic velocity forces at stations of one or more links (SI)."""

    link_index: np.ndarray   # (ns,)
    data: np.ndarray         # (ns, 21): arm (3, link axes, m), L·ds (3×3 row-major, N·s/m), Q·ds (3×3, N·s²/m²)
    nb: int

    @classmethod
    def for_links(cls, model, links: Sequence[int], *, linear=(0.0, 0.0, 0.0), quadratic=(0.0, 0.0, 0.0),
                  stations_per_link: int = 4) -> "DistributedForceTerm":
        """The law on ``links`` (``Model.links`` indices); linear (N·s/m²) and quadratic (N·s²/m³)
        coefficients per unit length: one value (all three directions), three (link axes x, y, z) or
        a 3×3 matrix (force axis, velocity axis; module docstring)."""
        lin = _mat3("linear", linear).reshape(-1)
        quad = _mat3("quadratic", quadratic).reshape(-1)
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
        return cls(np.array(li, dtype=np.int64), np.array(rows, float).reshape(-1, 21), model.nb)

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
        L = self.data[:, 3:12].reshape(-1, 3, 3)
        Q = self.data[:, 12:21].reshape(-1, 3, 3)
        fl = -(np.einsum("nij,nj->ni", L, u) + np.einsum("nij,nj->ni", Q, np.abs(u) * u))
        f = np.einsum("nij,nj->ni", A[k], fl)
        F = np.zeros((self.nb, 3))
        T = np.zeros((self.nb, 3))
        np.add.at(F, k, f)
        np.add.at(T, k, np.cross(arm, f))
        return F, T


