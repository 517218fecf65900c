"""Small meshes and colour scales the scene views draw (display only, no physics).

Frames: a tube lies along its local +y (the spar axis of a DSNM link frame, SPEC §1 body
frame at driver angle 0), metres.
"""
from __future__ import annotations

import numpy as np

#: viridis stops (matplotlib), low → high
VIRIDIS = np.array([(68, 1, 84), (59, 82, 139), (33, 145, 140), (94, 201, 98), (253, 231, 37)], float)


def quat_y_to(d) -> tuple[float, float, float, float]:
    """wxyz rotating +y onto the direction d."""
    y = np.array([0.0, 1.0, 0.0])
    d = np.asarray(d, float) / np.linalg.norm(d)
    c = float(np.dot(y, d))
    axis = np.cross(y, d)
    s = float(np.linalg.norm(axis))
    if s < 1e-12:
        return (1.0, 0.0, 0.0, 0.0) if c > 0 else (0.0, 0.0, 0.0, 1.0)
    ang = np.arctan2(s, c)
    axis = axis / s
    return (float(np.cos(ang / 2)), *(float(v) for v in np.sin(ang / 2) * axis))


def tube_y(y0: float, y1: float, radius: float, segments: int = 12,
           sharp_caps: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """Closed cylinder along +y from y0 to y1 (m) of ``radius`` (m): (vertices (V, 3) float32,
    faces (F, 3) uint32, outward winding). ``sharp_caps``: the caps get their own rings, so smoothed
    vertex normals are radial on the side and axial on the caps (and stay so under a per-axis
    instance scale, whichever way the renderer transforms normals)."""
    a = np.linspace(0.0, 2 * np.pi, segments, endpoint=False)
    ring = np.c_[radius * np.cos(a), np.zeros(segments), radius * np.sin(a)]
    v = np.vstack([ring + (0, y0, 0), ring + (0, y1, 0), [(0, y0, 0), (0, y1, 0)]])
    n = segments
    c0, c1 = (2 * n + 2, 3 * n + 2) if sharp_caps else (0, n)        # first vertex of each cap's ring
    if sharp_caps:
        v = np.vstack([v, ring + (0, y0, 0), ring + (0, y1, 0)])
    f = []
    for i in range(n):
        j = (i + 1) % n
        f += [(i, j, n + i), (j, n + j, n + i), (2 * n, c0 + j, c0 + i), (2 * n + 1, c1 + i, c1 + j)]
    return v.astype(np.float32), np.asarray(f, np.uint32)


def tube_x(x0: float, x1: float, radius: float, segments: int = 16) -> tuple[np.ndarray, np.ndarray]:
    """Closed cylinder along +x (the body's axis)."""
    v, f = tube_y(x0, x1, radius, segments)
    return v[:, [1, 0, 2]].copy(), f[:, ::-1].copy()


def mirror_y(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The mesh mirrored through the body's x–z plane (y → −y), winding kept outward."""
    v = np.asarray(vertices, np.float32).copy()
    v[:, 1] *= -1
    return v, np.asarray(faces, np.uint32)[:, ::-1].copy()


def mirror_pose(pos: np.ndarray, wxyz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Pose of the mirror image of a frame (y → −y): with M = diag(1, −1, 1), M R M has the
    quaternion (w, −x, y, −z); a point p maps to M p. Works on (..., 3)/(..., 4) arrays."""
    p = np.array(pos, float, copy=True)
    p[..., 1] *= -1
    q = np.array(wxyz, float, copy=True)
    q[..., 1] *= -1
    q[..., 3] *= -1
    return p, q


def strip_faces(n: int) -> np.ndarray:
    """Triangles of a strip between two polylines of n points each (vertices a0..an−1, b0..bn−1)."""
    f = []
    for i in range(n - 1):
        f += [(i, i + 1, n + i), (i + 1, n + i + 1, n + i)]
    return np.asarray(f, np.uint32)


def instance_rgb(rgb) -> np.ndarray:
    """uint8 (..., 3) to send as a viser batched mesh's ``batched_colors`` so that an instance shows
    the sRGB colour ``rgb`` (0–255) as a plain mesh of that ``color`` does: viser's client reads
    per-instance colours as linear RGB (``Color.setRGB``), a plain mesh's as sRGB, so the sRGB
    transfer function is undone here (IEC 61966-2-1)."""
    c = np.asarray(rgb, float) / 255.0
    lin = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    return np.round(lin * 255.0).astype(np.uint8)


def instance_rgb_shown(sent) -> np.ndarray:
    """The sRGB colour (0–255, float) an instance sent as ``sent`` (uint8, linear) shows: the inverse
    of :func:`instance_rgb` up to its rounding."""
    lin = np.asarray(sent, float) / 255.0
    return 255.0 * np.where(lin <= 0.0031308, 12.92 * lin, 1.055 * lin ** (1 / 2.4) - 0.055)


def colormap(u: np.ndarray) -> np.ndarray:
    """RGB uint8 (..., 3) of values u in [0, 1] on viridis."""
    u = np.clip(np.asarray(u, float), 0.0, 1.0) * (len(VIRIDIS) - 1)
    i = np.minimum(u.astype(int), len(VIRIDIS) - 2)
    f = (u - i)[..., None]
    return np.round(VIRIDIS[i] + f * (VIRIDIS[i + 1] - VIRIDIS[i])).astype(np.uint8)


#: the CCM studies' von Mises cutoff (Delrin, Table 2.2: κ4 = 1/45 MPa), Pa
YIELD_CUTOFF_PA = 45e6


def stress_colors(vm_pa: np.ndarray, vmax_pa: float) -> np.ndarray:
    """RGB (n, 3) uint8 of von Mises values on a blue→green→yellow→red scale over [0, vmax]."""
    stops = np.array([(40, 60, 200), (40, 180, 90), (240, 220, 40), (220, 30, 30)], float)
    u = np.clip(np.asarray(vm_pa, float) / max(vmax_pa, 1e-30), 0.0, 1.0) * (len(stops) - 1)
    i = np.minimum(u.astype(int), len(stops) - 2)
    f = (u - i)[:, None]
    return np.round(stops[i] + f * (stops[i + 1] - stops[i])).astype(np.uint8)
