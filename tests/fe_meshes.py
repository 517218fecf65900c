"""Test specimens meshed directly with gmsh (quadratic tets, C3D10/skfem order).

Used by the FE tests for analytic checks (a plain prismatic bar) and a simple
notch hinge with a contact slot. The CCM itself is meshed by geometry.mesh.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

# gmsh tet10 node order: 4 vertices, then edges (0,1),(1,2),(0,2),(0,3),(2,3),(1,3)
_GMSH_TO_SKFEM = [0, 1, 2, 3, 4, 5, 6, 7, 9, 8]


@dataclass
class SimpleTetMesh:
    points_m: np.ndarray
    tets: np.ndarray
    face_groups: dict = field(default_factory=dict)
    elem_groups: dict = field(default_factory=dict)


def _mesh_with_gmsh(build, size_m: float, face_selectors: dict, order: int = 2) -> SimpleTetMesh:
    import gmsh
    gmsh.initialize(["-noenv"])
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.NumThreads", 1)
        gmsh.model.add("specimen")
        build(gmsh.model.occ)
        gmsh.model.occ.synchronize()
        gmsh.option.setNumber("Mesh.MeshSizeMax", size_m)
        gmsh.option.setNumber("Mesh.MeshSizeMin", size_m / 3)
        gmsh.option.setNumber("Mesh.ElementOrder", order)
        gmsh.option.setNumber("Mesh.SecondOrderLinear", 1)
        gmsh.model.mesh.generate(3)
        tags, coords, _ = gmsh.model.mesh.getNodes()
        X = coords.reshape(-1, 3)
        idx = np.full(int(tags.max()) + 1, -1)
        idx[tags.astype(int)] = np.arange(len(tags))
        et, ent = gmsh.model.mesh.getElementsByType(11)
        T = idx[ent.astype(int)].reshape(-1, 10)[:, _GMSH_TO_SKFEM]
    finally:
        gmsh.finalize()
    used = np.unique(T)
    remap = np.full(len(X), -1)
    remap[used] = np.arange(len(used))
    X, T = X[used], remap[T]
    groups = {name: np.where(sel(X))[0] for name, sel in face_selectors.items()}
    return SimpleTetMesh(X, T, groups)


def bar_mesh(length_m=0.05, width_m=0.004, height_m=0.004, size_m=0.002) -> SimpleTetMesh:
    """Prismatic bar along y from y=0 (root) to y=L (tip), section centred on x=z=0."""
    def build(occ):
        occ.addBox(-width_m / 2, 0, -height_m / 2, width_m, length_m, height_m)
    tol = 1e-9
    return _mesh_with_gmsh(build, size_m, {"root": lambda X: np.abs(X[:, 1]) < tol,
                                           "tip": lambda X: np.abs(X[:, 1] - length_m) < tol})


def hinge_mesh(length_m=0.03, width_m=0.006, height_m=0.008, gap_m=0.00075, ligament_m=0.0015,
               size_m=0.0012, slot_from_top=True) -> SimpleTetMesh:
    """A block with a transverse slot of width gap_m through the width at mid-length,
    cut from the top face z = −h/2 down to leave a ligament of ligament_m at the bottom.
    Bending that moves the tip toward −z (negative φ about +x) closes the slot."""
    y0 = length_m / 2 - gap_m / 2
    def build(occ):
        b = occ.addBox(-width_m / 2, 0, -height_m / 2, width_m, length_m, height_m)
        s = occ.addBox(-width_m, y0, -height_m, 2 * width_m, gap_m, height_m / 2 + height_m / 2 - ligament_m + height_m / 2)
        occ.cut([(3, b)], [(3, s)])
    tol = 1e-9
    zt = height_m / 2 - ligament_m
    return _mesh_with_gmsh(build, size_m, {
        "root": lambda X: np.abs(X[:, 1]) < tol,
        "tip": lambda X: np.abs(X[:, 1] - length_m) < tol,
        "gap_root_side": lambda X: (np.abs(X[:, 1] - y0) < tol) & (X[:, 2] < zt + tol),
        "gap_tip_side": lambda X: (np.abs(X[:, 1] - y0 - gap_m) < tol) & (X[:, 2] < zt + tol)})
