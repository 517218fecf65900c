"""Batched rotation maps used by the co-rotational wing FE (SI, radians).

Nodal rotations are stored as total rotation vectors ψ (global frame,
R = exp([ψ]×)), so the nodal unknowns live in a vector space and every
generalised force is an ordinary gradient in (u, ψ). Joint angles follow
eq. 3.24–3.25 read as projection angles of the outer link's axes f (x) and
g (y) in the inner link's frame: φ = atan2(g_z, g_y), θ = atan2(−f_z, f_x),
ψ = atan2(−g_x, g_y) (exact for a single-axis rotation, equal to the
Bryant angles to first order).
"""
from __future__ import annotations

import numpy as np

__all__ = ["expm", "logm", "left_jacobian", "joint_angles", "rot_x"]


def _skew(v: np.ndarray) -> np.ndarray:
    z = np.zeros(v.shape[:-1])
    return np.stack([np.stack([z, -v[..., 2], v[..., 1]], -1),
                     np.stack([v[..., 2], z, -v[..., 0]], -1),
                     np.stack([-v[..., 1], v[..., 0], z], -1)], -2)


def expm(v: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) from rotation vectors (..., 3) (Rodrigues)."""
    v = np.asarray(v, dtype=float)
    th2 = np.einsum("...i,...i->...", v, v)
    th = np.sqrt(th2)
    small = th2 < 1e-8
    ths = np.where(small, 1.0, th)
    a = np.where(small, 1.0 - th2 / 6.0 + th2 * th2 / 120.0, np.sin(ths) / ths)
    b = np.where(small, 0.5 - th2 / 24.0 + th2 * th2 / 720.0, (1.0 - np.cos(ths)) / (ths * ths))
    K = _skew(v)
    KK = K @ K
    return np.eye(3) + a[..., None, None] * K + b[..., None, None] * KK


def logm(R: np.ndarray) -> np.ndarray:
    """Rotation vectors (..., 3) of rotation matrices (..., 3, 3), angle < π.

    Uses the quaternion (w ≥ 0) so that small angles keep full precision.
    """
    R = np.asarray(R, dtype=float)
    tr = R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2]
    w = 0.5 * np.sqrt(np.maximum(1.0 + tr, 0.0))
    # Shepperd: for w near 0 fall back to the largest diagonal (rare here).
    vx = R[..., 2, 1] - R[..., 1, 2]
    vy = R[..., 0, 2] - R[..., 2, 0]
    vz = R[..., 1, 0] - R[..., 0, 1]
    ok = w > 0.1
    ws = np.where(ok, w, 1.0)
    v = np.stack([vx, vy, vz], -1) / (4.0 * ws[..., None])
    if not np.all(ok):  # angle above ~168°: use the diagonal branch
        bad = ~ok
        Rb = R[bad]
        q = np.empty((Rb.shape[0], 4))
        for k, M in enumerate(Rb):
            i = int(np.argmax(np.diag(M)))
            j, l = (i + 1) % 3, (i + 2) % 3
            s = np.sqrt(max(1.0 + M[i, i] - M[j, j] - M[l, l], 1e-300)) * 2
            qq = np.empty(4)
            qq[0] = (M[l, j] - M[j, l]) / s
            qq[1 + i] = 0.25 * s
            qq[1 + j] = (M[j, i] + M[i, j]) / s
            qq[1 + l] = (M[l, i] + M[i, l]) / s
            if qq[0] < 0:
                qq = -qq
            q[k] = qq
        w = w.copy()
        w[bad] = q[:, 0]
        v[bad] = q[:, 1:]
    s = np.sqrt(np.einsum("...i,...i->...", v, v))
    ang = 2.0 * np.arctan2(s, w)
    small = s < 1e-12
    fac = np.where(small, 2.0 / np.where(w == 0, 1.0, w), ang / np.where(small, 1.0, s))
    return v * fac[..., None]


def left_jacobian(v: np.ndarray) -> np.ndarray:
    """T(ψ) with spatial angular velocity ω = T(ψ)·ψ̇ (and δθ = T δψ)."""
    v = np.asarray(v, dtype=float)
    th2 = float(v @ v)
    th = np.sqrt(th2)
    if th2 < 1e-8:
        a, b = 0.5 - th2 / 24.0, 1.0 / 6.0 - th2 / 120.0
    else:
        a, b = (1.0 - np.cos(th)) / th2, (th - np.sin(th)) / (th2 * th)
    K = _skew(v)
    return np.eye(3) + a * K + b * (K @ K)


def joint_angles(R_rel: np.ndarray) -> np.ndarray:
    """(φ, θ, ψ) of eq. 3.25 from relative rotations (..., 3, 3) in the inner link frame.

    Columns of R_rel are the outer link's x (f), y (g), z axes in the inner frame.
    """
    f = R_rel[..., :, 0]
    g = R_rel[..., :, 1]
    return np.stack([np.arctan2(g[..., 2], g[..., 1]),
                     np.arctan2(-f[..., 2], f[..., 0]),
                     np.arctan2(-g[..., 0], g[..., 1])], -1)


def rot_x(a: float) -> np.ndarray:
    """Rotation by ``a`` rad about x (the flapping axis)."""
    c, s = np.cos(a), np.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
