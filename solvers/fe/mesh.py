"""The FE's view of a tetrahedral mesh: checks and derived sets (no meshing here).

Accepts any object with ``points_m`` (n,3) m, ``tets`` (ne,10) in skfem/C3D10
order, ``face_groups`` {name: faces (m,3|6) node ids or a 1-D node-id array}
and optionally ``elem_groups`` — e.g. ``geometry.mesh.TetMesh``. The mesh is
refused (ValueError) when a needed group is missing or empty, or when an
element is inverted or degenerate (det J ≤ 0 at a quadrature point or vertex).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .elements import EDGES, geometry_at_qp

__all__ = ["FEMesh", "as_femesh", "boundary_faces"]

_TET_FACES = ((0, 1, 2), (0, 1, 3), (0, 2, 3), (1, 2, 3))
_EDGE_ID = {frozenset(e): 4 + k for k, e in enumerate(EDGES)}


def boundary_faces(tets: np.ndarray) -> np.ndarray:
    """Boundary faces (m, 6) of a P2 tet mesh: corners a, b, c then midsides ab, bc, ac."""
    faces = []
    for f in _TET_FACES:
        a, b, c = f
        mids = [_EDGE_ID[frozenset((a, b))], _EDGE_ID[frozenset((b, c))], _EDGE_ID[frozenset((a, c))]]
        faces.append(tets[:, [a, b, c] + mids])
    F = np.concatenate(faces)
    key = np.sort(F[:, :3], axis=1)
    _, inv, cnt = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    return F[cnt[inv.ravel()] == 1]


@dataclass(frozen=True)
class FEMesh:
    """Checked mesh: points_m (n,3), tets (ne,10), faces {group: (m,6)}, node sets, elem groups."""

    points_m: np.ndarray
    tets: np.ndarray
    faces: dict
    nodes: dict
    elem_groups: dict

    @property
    def n_nodes(self) -> int:
        return len(self.points_m)


def _group_faces(name: str, g, bfaces: np.ndarray, n_nodes: int) -> np.ndarray:
    g = np.asarray(g)
    if g.size == 0:
        raise ValueError(f"mesh face group {name!r} is empty")
    if not np.issubdtype(g.dtype, np.integer) or g.min() < 0 or g.max() >= n_nodes:
        raise ValueError(f"mesh face group {name!r} holds node ids outside [0, {n_nodes})")
    if g.ndim == 1:
        mask = np.zeros(n_nodes, bool)
        mask[g] = True
        sel = mask[bfaces[:, :3]].all(axis=1)
    else:
        key = {tuple(sorted(f)) for f in g[:, :3].tolist()}
        sel = np.array([tuple(sorted(f)) in key for f in bfaces[:, :3].tolist()])
    if not sel.any():
        raise ValueError(f"mesh face group {name!r} matches no boundary face of the mesh")
    return bfaces[sel]


def as_femesh(mesh, required=("root", "tip")) -> FEMesh:
    """Check ``mesh`` and derive boundary faces and node sets of its face groups."""
    for attr in ("points_m", "tets", "face_groups"):
        if not hasattr(mesh, attr):
            raise ValueError(f"mesh has no attribute {attr!r}; a TetMesh with points_m, tets, face_groups is required")
    X = np.asarray(mesh.points_m, dtype=float)
    T = np.asarray(mesh.tets)
    if X.ndim != 2 or X.shape[1] != 3 or not np.all(np.isfinite(X)):
        raise ValueError(f"mesh points_m must be finite (n, 3) metres, got shape {X.shape}")
    if T.ndim != 2 or T.shape[1] != 10:
        raise ValueError(f"mesh tets must be (ne, 10) quadratic tetrahedra, got shape {T.shape}")
    if T.min() < 0 or T.max() >= len(X):
        raise ValueError("mesh tets reference nodes that do not exist")
    T = T.astype(np.int64)
    _, _, det = geometry_at_qp(X, T)
    _, _, detv = geometry_at_qp(X, T, xi=np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]),
                                w=np.ones(4))
    scale = np.abs(det).max()
    bad = np.where((det.min(axis=1) <= 1e-9 * scale) | (detv.min(axis=1) <= 1e-9 * scale))[0]
    if len(bad):
        raise ValueError(f"mesh has {len(bad)} inverted or degenerate element(s) (first: element {bad[0]}, "
                         f"det J = {min(det[bad[0]].min(), detv[bad[0]].min()):.3g}); "
                         f"every element needs det J > 0")
    groups = dict(mesh.face_groups)
    missing = [g for g in required if g not in groups]
    if missing:
        raise ValueError(f"mesh is missing face group(s) {missing}; it has {sorted(groups)}")
    bf = boundary_faces(T)
    faces = {name: _group_faces(name, g, bf, len(X)) for name, g in groups.items()}
    nodes = {name: np.unique(f) for name, f in faces.items()}
    if len(np.intersect1d(nodes["root"], nodes["tip"])):
        raise ValueError("mesh face groups 'root' and 'tip' share nodes")
    eg = {k: np.asarray(v, dtype=np.int64) for k, v in dict(getattr(mesh, "elem_groups", {}) or {}).items()}
    return FEMesh(X, T, faces, nodes, eg)
