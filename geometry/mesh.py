"""Tetrahedral meshes of CCM solids and of plain bars, made with gmsh (SPEC §3–4).

The one mesh type, :class:`TetMesh`, is what the FE solvers take. Node order is
scikit-fem's, so a mesh goes straight into skfem::

    from skfem import MeshTet, MeshTet2
    m = (MeshTet2 if mesh.order == 2 else MeshTet)(mesh.points_m.T, mesh.tets.T)

Element node order (0-based, the VTK/meshio order that skfem's
``MeshTet2.__post_init__`` expects, edges as in ``skfem.refdom.RefTet.edges``):

* linear, 4 nodes: vertices v0..v3, positively oriented
  (det[v1−v0, v2−v0, v3−v0] > 0);
* quadratic, 10 nodes: v0..v3, then the midside nodes of edges
  (0,1), (1,2), (0,2), (0,3), (1,3), (2,3). Edges are straight
  (gmsh ``Mesh.SecondOrderLinear``): midside nodes sit at edge midpoints, so the
  Jacobian is constant in each element and positive when the vertex volume is.

Face groups hold boundary triangles with outward normals by the right-hand rule
(a, b, c): (b − a) × (c − a) points out of the solid; quadratic faces add the
midside nodes of edges (a,b), (b,c), (a,c) — the order of ``skfem.refdom.RefTri``.

Meshing path for a CCM: manifold3d triangle mesh → gmsh discrete surface
(``classifySurfaces`` + ``createGeometry``) → volume → tets; the size field is
refined in the hinge and on the two gap faces. Manifold stores float32
coordinates, so every group is picked geometrically with a tolerance, not by
exact coordinates. Units: metres inside the mesh.
"""
from __future__ import annotations

import math
import threading
from dataclasses import dataclass, field
from typing import Callable, Mapping, Optional

import numpy as np

from .validate import check_choice, check_positive

__all__ = ["TetMesh", "MeshQuality", "mesh_box", "mesh_ccm", "TET10_EDGES", "CCM_FACE_GROUPS",
           "CCM_ELEM_GROUPS", "MESH_DENSITIES_M", "mesh_density_kwargs"]

#: local vertex pairs of the six midside nodes (nodes 4..9) of a quadratic tet
TET10_EDGES: tuple[tuple[int, int], ...] = ((0, 1), (1, 2), (0, 2), (0, 3), (1, 3), (2, 3))
_EDGE_SLOT = {frozenset(e): 4 + i for i, e in enumerate(TET10_EDGES)}
#: outward-oriented local faces of a positively oriented tet
_TET_FACES = ((0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3))

CCM_FACE_GROUPS = ("root", "tip", "gap_root_side", "gap_tip_side")
CCM_ELEM_GROUPS = ("hinge",)

_GMSH_LOCK = threading.Lock()


@dataclass(frozen=True)
class MeshQuality:
    """Quality report of a :class:`TetMesh`.

    ``quality`` is the mean-ratio shape measure of the vertex tetrahedron,
    q = 12·(3V)^(2/3) / Σ l²  (1 for a regular tet, → 0 for a sliver; < 0 would
    be inverted). ``dofs`` = 3 × nodes (displacement DOF of a solid mesh).
    """

    elements: int
    nodes: int
    dofs: int
    order: int
    min_quality: float
    mean_quality: float

    def to_dict(self) -> dict:
        return dict(elements=self.elements, nodes=self.nodes, dofs=self.dofs, order=self.order,
                    min_quality=self.min_quality, mean_quality=self.mean_quality)


@dataclass(frozen=True, eq=False)
class TetMesh:
    """A tetrahedral mesh in metres, skfem node order (see the module docstring).

    points_m: (N, 3) float node coordinates, m.
    tets: (M, 4) or (M, 10) int node indices per element.
    order: 1 (linear) or 2 (quadratic).
    face_groups: name → (K, 3|6) int boundary triangles, outward normals.
        A CCM mesh has "root" (y = 0), "tip" (y = L), "gap_root_side" and
        "gap_tip_side" (the two faces of the angled contact gap).
    elem_groups: name → int array of element indices ("hinge" for a CCM).
    """

    points_m: np.ndarray
    tets: np.ndarray
    order: int
    face_groups: Mapping[str, np.ndarray] = field(default_factory=dict)
    elem_groups: Mapping[str, np.ndarray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        check_choice("order", self.order, (1, 2))
        p = np.ascontiguousarray(self.points_m, dtype=float)
        t = np.ascontiguousarray(self.tets, dtype=np.int64)
        npe = 4 if self.order == 1 else 10
        if p.ndim != 2 or p.shape[1] != 3:
            raise ValueError(f"points_m has shape {p.shape}; (N, 3) is required")
        if t.ndim != 2 or t.shape[1] != npe:
            raise ValueError(f"tets has shape {t.shape}; (M, {npe}) is required for order {self.order}")
        if not np.all(np.isfinite(p)):
            raise ValueError("points_m contains NaN or infinite coordinates")
        if t.size and (t.min() < 0 or t.max() >= len(p)):
            raise ValueError(f"tets index nodes outside [0, {len(p) - 1}]")
        nf = 3 if self.order == 1 else 6
        fg = {}
        for k, v in dict(self.face_groups).items():
            a = np.ascontiguousarray(v, dtype=np.int64).reshape(-1, nf)
            a.setflags(write=False)
            fg[str(k)] = a
        eg = {}
        for k, v in dict(self.elem_groups).items():
            a = np.ascontiguousarray(v, dtype=np.int64).ravel()
            a.setflags(write=False)
            eg[str(k)] = a
        p.setflags(write=False)
        t.setflags(write=False)
        object.__setattr__(self, "points_m", p)
        object.__setattr__(self, "tets", t)
        object.__setattr__(self, "face_groups", fg)
        object.__setattr__(self, "elem_groups", eg)

    # --- measures -------------------------------------------------------
    @property
    def n_nodes(self) -> int:
        return int(len(self.points_m))

    @property
    def n_elements(self) -> int:
        return int(len(self.tets))

    @property
    def dofs(self) -> int:
        """Displacement degrees of freedom, 3 per node."""
        return 3 * self.n_nodes

    def signed_volumes_m3(self) -> np.ndarray:
        """Signed volume of each element's vertex tetrahedron, m³ (exact for straight edges)."""
        p = self.points_m
        v0, v1, v2, v3 = (p[self.tets[:, i]] for i in range(4))
        return np.einsum("ij,ij->i", np.cross(v1 - v0, v2 - v0), v3 - v0) / 6.0

    def volume_m3(self) -> float:
        """Total volume, m³."""
        return float(self.signed_volumes_m3().sum())

    def element_quality(self) -> np.ndarray:
        """Mean-ratio quality of each element (1 regular, 0 degenerate, < 0 inverted)."""
        p = self.points_m
        v = [p[self.tets[:, i]] for i in range(4)]
        vol = self.signed_volumes_m3()
        l2 = sum(np.einsum("ij,ij->i", v[a] - v[b], v[a] - v[b]) for a, b in TET10_EDGES)
        return 12.0 * np.sign(vol) * np.cbrt(3.0 * np.abs(vol)) ** 2 / l2

    def quality(self) -> MeshQuality:
        """Element count, nodes, DOF (3·nodes), min and mean quality."""
        q = self.element_quality()
        return MeshQuality(elements=self.n_elements, nodes=self.n_nodes, dofs=self.dofs, order=self.order,
                           min_quality=float(q.min()) if q.size else float("nan"),
                           mean_quality=float(q.mean()) if q.size else float("nan"))

    def face_area_m2(self, group: str) -> float:
        """Area of a face group (flat triangles through its vertices), m²."""
        f = self.face_groups[group][:, :3]
        p = self.points_m
        return float(0.5 * np.linalg.norm(np.cross(p[f[:, 1]] - p[f[:, 0]], p[f[:, 2]] - p[f[:, 0]]), axis=1).sum())

    def face_normals(self, group: str) -> np.ndarray:
        """Unit outward normals of the triangles of a face group, (K, 3)."""
        f = self.face_groups[group][:, :3]
        p = self.points_m
        n = np.cross(p[f[:, 1]] - p[f[:, 0]], p[f[:, 2]] - p[f[:, 0]])
        return n / np.linalg.norm(n, axis=1, keepdims=True)

    def group_nodes(self, group: str) -> np.ndarray:
        """Sorted unique node indices of a face group (including midside nodes)."""
        return np.unique(self.face_groups[group])

    def boundary_faces(self) -> np.ndarray:
        """All boundary triangles, (K, 3|6), outward normals."""
        return _boundary_faces(self.tets, self.order)

    def check(self, required: tuple[str, ...] = ()) -> "TetMesh":
        """Raise ValueError on inverted/degenerate elements, curved or misplaced midside
        nodes, missing or empty groups, or group indices out of range; return self."""
        vol = self.signed_volumes_m3()
        if self.n_elements == 0:
            raise ValueError("mesh has no elements")
        bad = np.flatnonzero(vol <= 0.0)
        if bad.size:
            raise ValueError(f"mesh has {bad.size} inverted or degenerate elements (first: {int(bad[0])}, "
                             f"signed volume {vol[bad[0]]:.3g} m³); all volumes must be > 0")
        if self.order == 2:
            p = self.points_m
            scale = np.cbrt(np.abs(vol)).min()
            for j, (a, b) in enumerate(TET10_EDGES):
                err = np.linalg.norm(p[self.tets[:, 4 + j]] - 0.5 * (p[self.tets[:, a]] + p[self.tets[:, b]]), axis=1)
                if err.max() > 1e-6 * max(scale, 1e-12) + 1e-12:
                    raise ValueError(f"midside node of edge {a}-{b} is off its edge midpoint by {err.max():.3g} m; "
                                     "straight-sided quadratic tets are required")
        for name in required:
            if name not in self.face_groups and name not in self.elem_groups:
                raise ValueError(f"mesh group {name!r} is missing; required groups: {list(required)}")
        for name, g in self.face_groups.items():
            if g.size == 0:
                raise ValueError(f"face group {name!r} is empty")
            if g.max() >= self.n_nodes:
                raise ValueError(f"face group {name!r} indexes a node outside the mesh")
        for name, g in self.elem_groups.items():
            if g.size == 0:
                raise ValueError(f"element group {name!r} is empty")
            if g.max() >= self.n_elements:
                raise ValueError(f"element group {name!r} indexes an element outside the mesh")
        return self

    def to_skfem(self):
        """The same mesh as ``skfem.MeshTet`` (order 1) or ``skfem.MeshTet2`` (order 2)."""
        from skfem import MeshTet, MeshTet2  # optional dependency for this one helper
        cls = MeshTet2 if self.order == 2 else MeshTet
        return cls(np.ascontiguousarray(self.points_m.T), np.ascontiguousarray(self.tets.T))


# --- helpers ---------------------------------------------------------------

def _boundary_faces(tets: np.ndarray, order: int) -> np.ndarray:
    """Faces that belong to exactly one element, outward oriented; (K, 3) or (K, 6)."""
    f = np.concatenate([tets[:, list(lf)] for lf in _TET_FACES])  # (4M, 3)
    key = np.sort(f, axis=1)
    _, inv, cnt = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    once = cnt[inv.ravel()] == 1
    faces = f[once]
    if order == 1:
        return faces
    m = len(tets)
    elem = np.tile(np.arange(m), 4)[once]
    which = np.repeat(np.arange(4), m)[once]
    out = np.empty((len(faces), 6), dtype=np.int64)
    out[:, :3] = faces
    for k, (i, j) in enumerate(((0, 1), (1, 2), (0, 2))):
        for lf_idx, lf in enumerate(_TET_FACES):
            sel = which == lf_idx
            slot = _EDGE_SLOT[frozenset((lf[i], lf[j]))]
            out[sel, 3 + k] = tets[elem[sel], slot]
    return out


def _pick_faces(points: np.ndarray, faces: np.ndarray, point: np.ndarray, normal: np.ndarray,
                tol_m: float, cos_tol: float = 0.98,
                keep: Optional[Callable[[np.ndarray], np.ndarray]] = None) -> np.ndarray:
    """Boundary faces lying on the plane (point, outward ``normal``) within ``tol_m``."""
    normal = np.asarray(normal, float) / np.linalg.norm(normal)
    tri = points[faces[:, :3]]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    dist = np.abs((tri - point) @ normal).max(axis=1)
    sel = (dist <= tol_m) & (n @ normal >= cos_tol)
    if keep is not None:
        sel &= keep(tri.mean(axis=1))
    return faces[sel]


class _Gmsh:
    """Context manager: a fresh, quiet, non-interruptible gmsh session under a lock."""

    def __enter__(self):
        import gmsh
        _GMSH_LOCK.acquire()
        try:
            if gmsh.isInitialized():
                gmsh.finalize()
            gmsh.initialize(readConfigFiles=False, interruptible=False)
            gmsh.option.setNumber("General.Terminal", 0)
            gmsh.option.setNumber("General.Verbosity", 1)
            gmsh.option.setNumber("General.NumThreads", 1)
            gmsh.option.setNumber("Mesh.SecondOrderLinear", 1)
        except BaseException:
            _GMSH_LOCK.release()
            raise
        self.gmsh = gmsh
        return gmsh

    def __exit__(self, *exc):
        try:
            self.gmsh.finalize()
        finally:
            _GMSH_LOCK.release()
        return False


_GMSH_TET = {1: 4, 2: 11}
# gmsh tet10 node order: v0..v3, edges (0,1),(1,2),(0,2),(0,3),(2,3),(1,3) -> skfem/VTK swaps the last two
_GMSH10_TO_SKFEM = np.array([0, 1, 2, 3, 4, 5, 6, 7, 9, 8])


def _extract_tets(gmsh, order: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodes (N,3) and tets (M,4|10) of the current gmsh model, compacted, positively oriented."""
    tags, coords, _ = gmsh.model.mesh.getNodes()
    coords = coords.reshape(-1, 3)
    etypes, _, enodes = gmsh.model.mesh.getElements(dim=3)
    want = _GMSH_TET[order]
    conn = None
    for et, en in zip(etypes, enodes):
        if et == want:
            conn = np.asarray(en, dtype=np.int64).reshape(-1, 4 if order == 1 else 10)
    if conn is None:
        raise RuntimeError("gmsh produced no tetrahedra")
    if order == 2:
        conn = conn[:, _GMSH10_TO_SKFEM]
    used = np.unique(conn)
    lookup = np.full(int(max(tags.max(), used.max())) + 1, -1, dtype=np.int64)
    tag_index = np.full(int(tags.max()) + 1, -1, dtype=np.int64)
    tag_index[tags.astype(np.int64)] = np.arange(len(tags))
    lookup[used] = np.arange(len(used))
    pts = coords[tag_index[used]]
    t = lookup[conn]
    # orient positively (gmsh does, but make it a guarantee)
    p0, p1, p2, p3 = (pts[t[:, i]] for i in range(4))
    neg = np.einsum("ij,ij->i", np.cross(p1 - p0, p2 - p0), p3 - p0) < 0
    if neg.any():
        t = t.copy()
        t[neg, 1], t[neg, 2] = t[neg, 2].copy(), t[neg, 1].copy()
        if order == 2:  # swap v1<->v2: edges (0,1)<->(0,2), (1,3)<->(2,3); (1,2) stays
            t[neg, 4], t[neg, 6] = t[neg, 6].copy(), t[neg, 4].copy()
            t[neg, 8], t[neg, 9] = t[neg, 9].copy(), t[neg, 8].copy()
    return pts, t


def mesh_box(lx: float, ly: float, lz: float, order: int = 2, size_m: Optional[float] = None) -> TetMesh:
    """Tet mesh of a prismatic bar x ∈ [−lx/2, lx/2], y ∈ [0, ly], z ∈ [−lz/2, lz/2] (m).

    Face groups "root" (y = 0) and "tip" (y = ly); no element groups. ``size_m``
    is the target element size (default: min(lx, ly, lz)/3). For FE tests against
    beam theory.
    """
    lx = check_positive("lx", lx, "m")
    ly = check_positive("ly", ly, "m")
    lz = check_positive("lz", lz, "m")
    check_choice("order", order, (1, 2))
    h = min(lx, ly, lz) / 3.0 if size_m is None else check_positive("size_m", size_m, "m")
    if max(lx, ly, lz) / h > 400:
        raise ValueError(f"size_m = {h:.3g} m is too small for a {max(lx, ly, lz):.3g} m bar; "
                         f"at most 400 elements along an edge are allowed")
    with _Gmsh() as gmsh:
        gmsh.model.add("box")
        gmsh.model.occ.addBox(-lx / 2, 0.0, -lz / 2, lx, ly, lz)
        gmsh.model.occ.synchronize()
        gmsh.option.setNumber("Mesh.MeshSizeMin", h)
        gmsh.option.setNumber("Mesh.MeshSizeMax", h)
        gmsh.model.mesh.generate(3)
        if order == 2:
            gmsh.model.mesh.setOrder(2)
        pts, t = _extract_tets(gmsh, order)
    bf = _boundary_faces(t, order)
    tol = 1e-6 * max(lx, ly, lz)
    groups = {"root": _pick_faces(pts, bf, np.zeros(3), np.array([0.0, -1.0, 0.0]), tol),
              "tip": _pick_faces(pts, bf, np.array([0.0, ly, 0.0]), np.array([0.0, 1.0, 0.0]), tol)}
    return TetMesh(pts, t, order, face_groups=groups).check(required=("root", "tip"))


#: default sizes for a CCM mesh (metres): global, in the hinge, on the gap faces
DEFAULT_SIZE_M = 5.0e-3
DEFAULT_GAP_SIZE_M = 1.0e-3
#: the default hinge size is Rt / DEFAULT_HINGE_DIVISIONS (≈ 3 quadratic elements through the ring)
DEFAULT_HINGE_DIVISIONS = 3.25
SIZE_GRADING = 0.5  # element size grows by this much per unit distance from a refined zone
#: named mesh densities: (global, hinge, gap) sizes in metres, None = the default rule of
#: :func:`mesh_ccm`. "coarse" is CI's (4 mm uniform, ≈9 % stiff in upstroke rotation against a
#: 0.6 mm ring mesh), "default" is graded (5 mm cap, Rt/3.25 ring, 1 mm gap; ≈4 % stiff, 2.4 mm
#: uniform before session 9), "fine" is the study's check (docs/decisions.md, Fig. 2.9 study and
#: "Graded CCM mesh (issue 17, session 9, mesh19)").
MESH_DENSITIES_M = {"coarse": (4.0e-3, 2.0e-3, 2.0e-3), "default": (None, None, None),
                    "fine": (1.2e-3, 0.8e-3, 0.5e-3)}


def mesh_density_kwargs(name: str) -> dict:
    """:func:`mesh_ccm` keyword sizes of a named density (see MESH_DENSITIES_M)."""
    check_choice("mesh", name, tuple(MESH_DENSITIES_M))
    return {k: v for k, v in zip(("size_m", "hinge_size_m", "gap_size_m"), MESH_DENSITIES_M[name]) if v is not None}


def mesh_ccm(design, order: int = 2, size_m: Optional[float] = None, hinge_size_m: Optional[float] = None,
             gap_size_m: Optional[float] = None, rigid_bores: bool = True,
             progress: Optional[Callable[[float, str], None]] = None) -> TetMesh:
    """Tet mesh of a CCM (``geometry.ccm.CCMDesign``; refused designs raise ValueError).

    Groups: faces "root" (y = 0), "tip" (y = L), "gap_root_side", "gap_tip_side"
    (picked on the planes of :func:`geometry.ccm.gap_faces` with outward normals);
    elements "hinge" (centroid inside the half ring). Sizes (m): ``size_m`` global, the cap
    reached far from the refined zones (default 5 mm: the end blocks are ~15× stiffer than
    the ring and need no 2.4 mm elements, docs/decisions.md "Graded CCM mesh (issue 17,
    session 9, mesh19)"), ``hinge_size_m`` in the half ring (default Rt/DEFAULT_HINGE_DIVISIONS
    = Rt/3.25, ≤ size_m), ``gap_size_m`` on the gap faces (default 1.0 mm); the size grows by
    SIZE_GRADING per unit distance away from the refined zones. ``progress(frac, msg)``
    is called a few times. Straight-sided quadratic tets (order 2) by default.
    ``rigid_bores`` (as-made designs only): the bonded spar makes each spar bore's wall and
    bottom part of the rigid root / tip (default); False leaves only the end faces rigid, the
    bore empty (the hypothesis "rigid root and tip surfaces" of §2.3.1 read literally, tested
    in docs/decisions.md, issue 15).
    """
    from .ccm import CCMDesign, build_solid, gap_faces, joint_frame
    if not isinstance(design, CCMDesign):
        raise ValueError(f"design must be a CCMDesign, got {type(design).__name__}")
    check_choice("order", order, (1, 2))
    h = DEFAULT_SIZE_M if size_m is None else check_positive("size_m", size_m, "m")
    hh = min(h, design.rt_m / DEFAULT_HINGE_DIVISIONS) if hinge_size_m is None else check_positive("hinge_size_m", hinge_size_m, "m")
    hg = min(h, DEFAULT_GAP_SIZE_M) if gap_size_m is None else check_positive("gap_size_m", gap_size_m, "m")
    for name, v in (("size_m", h), ("hinge_size_m", hh), ("gap_size_m", hg)):
        if not 0.1e-3 <= v <= 10e-3:
            raise ValueError(f"{name} = {v * 1e3:.6g} mm is outside the allowed range [0.1, 10] mm")
    _report(progress, 0.0, "building solid")
    solid = build_solid(design)
    jf = joint_frame(design)
    gr, gt = gap_faces(design)
    L = design.length_m
    ri, ro, g = design.inner_radius_m, design.outer_radius_m, design.gap_m
    o, ea, ep, ez = jf.origin_m * 1e3, jf.axis, jf.across, jf.down
    gd, gn = jf.gap_dir, jf.gap_normal
    ri_mm, ro_mm, g2_mm = ri * 1e3, ro * 1e3, 0.5 * g * 1e3
    h_mm, hh_mm, hg_mm = h * 1e3, hh * 1e3, hg * 1e3

    ox, oy, oz = (float(v) for v in o)
    ezx, ezy, ezz = (float(v) for v in ez)
    epx, epy, epz = (float(v) for v in ep)
    gdx, gdy, gdz = (float(v) for v in gd)
    gnx, gny, gnz = (float(v) for v in gn)
    hypot = math.hypot

    def size_at(x: float, y: float, z: float) -> float:
        """Target size (mm) at a point (mm): plain floats, called ~10⁵ times by gmsh."""
        rx, ry, rz = x - ox, y - oy, z - oz
        zl = rx * ezx + ry * ezy + rz * ezz
        rad = hypot(rx * epx + ry * epy + rz * epz, zl)
        dh = max(0.0, rad - ro_mm, ri_mm - rad, -zl)
        t = rx * gdx + ry * gdy + rz * gdz
        s_ = abs(rx * gnx + ry * gny + rz * gnz) - g2_mm
        dg = abs(s_) if t >= 0.0 else hypot(s_, t)
        return min(h_mm, hh_mm + SIZE_GRADING * dh, hg_mm + SIZE_GRADING * dg)

    verts_mm = solid.vertices_m * 1e3
    faces = solid.faces
    with _Gmsh() as gmsh:
        gmsh.model.add("ccm")
        tag = gmsh.model.addDiscreteEntity(2)
        gmsh.model.mesh.addNodes(2, tag, np.arange(1, len(verts_mm) + 1), verts_mm.ravel())
        gmsh.model.mesh.addElementsByType(tag, 2, np.arange(1, len(faces) + 1), (faces + 1).ravel())
        # 30° splits the block into its faces and keeps each 64-gon cylinder whole (5.6° facets); the
        # as-made end taper meets the side faces at ~11°, so it needs 10° to stay a separate surface
        gmsh.model.mesh.classifySurfaces(math.radians(10.0 if design.end_side_m is not None else 30.0),
                                         True, True, math.pi)
        gmsh.model.mesh.createGeometry()
        surfs = [t for _, t in gmsh.model.getEntities(2)]
        loop = gmsh.model.geo.addSurfaceLoop(surfs)
        gmsh.model.geo.addVolume([loop])
        gmsh.model.geo.synchronize()
        for opt in ("Mesh.MeshSizeExtendFromBoundary", "Mesh.MeshSizeFromPoints", "Mesh.MeshSizeFromCurvature"):
            gmsh.option.setNumber(opt, 0)
        gmsh.option.setNumber("Mesh.MeshSizeMax", h_mm)
        gmsh.option.setNumber("Mesh.MeshSizeMin", min(hh_mm, hg_mm))
        gmsh.option.setNumber("Mesh.Optimize", 1)
        gmsh.option.setNumber("Mesh.OptimizeNetgen", 1)  # removes slivers at skewed side-face cuts
        gmsh.model.mesh.setSizeCallback(lambda dim, tag, x, y, z, lc: size_at(x, y, z))
        _report(progress, 0.1, "meshing surfaces")
        gmsh.model.mesh.generate(2)
        _report(progress, 0.4, "meshing volume")
        gmsh.model.mesh.generate(3)
        if order == 2:
            _report(progress, 0.8, "quadratic nodes")
            gmsh.model.mesh.setOrder(2)
        pts_mm, t = _extract_tets(gmsh, order)
    pts = pts_mm * 1e-3
    bf = _boundary_faces(t, order)
    tol = 2e-6
    groups = {
        "root": _pick_faces(pts, bf, np.zeros(3), np.array([0.0, -1.0, 0.0]), tol),
        "tip": _pick_faces(pts, bf, np.array([0.0, L, 0.0]), np.array([0.0, 1.0, 0.0]), tol),
        "gap_root_side": _pick_faces(pts, bf, gr.point_m, gr.normal, tol),
        "gap_tip_side": _pick_faces(pts, bf, gt.point_m, gt.normal, tol),
    }
    if design.bore_diameter_m > 0.0 and rigid_bores:
        # the spar is bonded into its bore (§5.6.1) and is ~100× stiffer than Delrin: the bore's
        # wall and bottom belong to the rigid root / tip, like the end faces
        from .ccm import end_regions_m
        t0, t1 = end_regions_m(design)
        rb = 0.5 * design.bore_diameter_m + tol
        tri = pts[bf[:, :3]]
        inside = (np.hypot(tri[..., 0], tri[..., 2]) <= rb).all(axis=1)
        for name, sel in (("root", (tri[..., 1] <= t0 + tol).all(axis=1)),
                          ("tip", (tri[..., 1] >= L - t1 - tol).all(axis=1))):
            groups[name] = np.concatenate([groups[name], bf[inside & sel]])
    cen = pts[t[:, :4]].mean(axis=1)
    loc = jf.to_local(cen)
    rad = np.hypot(loc[:, 1], loc[:, 2])
    hinge = np.flatnonzero((loc[:, 2] >= 0.0) & (rad >= ri) & (rad <= ro))
    mesh = TetMesh(pts, t, order, face_groups=groups, elem_groups={"hinge": hinge})
    mesh.check(required=CCM_FACE_GROUPS + CCM_ELEM_GROUPS)
    _report(progress, 1.0, f"{mesh.n_elements} elements, {mesh.dofs} DOF")
    return mesh


def _report(progress, frac: float, msg: str) -> None:
    if progress is not None:
        progress(min(1.0, max(0.0, frac)), msg)
