"""Free-flight kinematics (dissertation §5.6.3, §5.7, App. D; SPEC §7).

Frames: inertial I (x along the tether, z down), body O at the reference
centre of mass (x nose, y right wing, z underside). ``R_OI`` rotates inertial
components into body components, eq. 5.11: ``R_OI = Rφ Rθ Rψ`` (aerospace
3-2-1; ``rot_x``, ``rot_y``, ``rot_z`` below are those factors).

Implemented:

* eq. 5.13–5.19 body attitude and CM from HEAD, NOSE and the shoulders
  (:func:`attitude_from_markers`) — and an exact least-squares alternative
  (:func:`attitude_svd`) for marker sets where the head–nose line is not in the
  body x–z plane;
* eq. 5.12 tether free-flight test (:func:`free_flight_mask`);
* eq. 5.23 the 5-point derivative (:func:`five_point_derivative`);
* eq. 5.20–5.21 advance ratios (:func:`advance_ratios`);
* eq. 5.22, 5.24 uncertainties (:func:`angle_uncertainty`, :func:`frequency_uncertainty`);
* eq. 5.25–5.26 the pitch-agility morphing terms (:func:`pitch_agility_terms`) and
  their per-cycle ranges per marker (:func:`agility_ranges`), with App. D's blade-element
  angles D.12–D.15 (:func:`blade_element_angles`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from geometry.validate import check_positive

__all__ = [
    "rot_x", "rot_y", "rot_z", "dcm_body_from_inertial", "attitude_from_markers", "attitude_svd",
    "free_flight_mask", "five_point_derivative", "advance_ratios", "angle_uncertainty",
    "frequency_uncertainty", "blade_element_angles", "pitch_agility_terms", "agility_ranges",
    "BodyMarkers", "Attitude",
]


def rot_x(phi):
    """Rφ of eq. 5.11 (components into a frame rolled by φ) for scalar or array φ: (..., 3, 3)."""
    c, s = np.cos(phi), np.sin(phi)
    o, z = np.ones_like(c), np.zeros_like(c)
    return np.stack([np.stack([o, z, z], -1), np.stack([z, c, s], -1), np.stack([z, -s, c], -1)], -2)


def rot_y(theta):
    """Rθ of eq. 5.11."""
    c, s = np.cos(theta), np.sin(theta)
    o, z = np.ones_like(c), np.zeros_like(c)
    return np.stack([np.stack([c, z, -s], -1), np.stack([z, o, z], -1), np.stack([s, z, c], -1)], -2)


def rot_z(psi):
    """Rψ of eq. 5.11."""
    c, s = np.cos(psi), np.sin(psi)
    o, z = np.ones_like(c), np.zeros_like(c)
    return np.stack([np.stack([c, s, z], -1), np.stack([-s, c, z], -1), np.stack([z, z, o], -1)], -2)


def dcm_body_from_inertial(phi, theta, psi) -> np.ndarray:
    """``R_OI = Rφ Rθ Rψ`` (eq. 5.11), shape (..., 3, 3)."""
    return rot_x(phi) @ rot_y(theta) @ rot_z(psi)


@dataclass(frozen=True)
class BodyMarkers:
    """Reference (body-frame, m) positions of the body markers relative to the CM.

    ``head_m``, ``nose_m``, ``lsh_m``, ``rsh_m``: (3,) each. The head→nose line
    should lie in the body x–z plane for eq. 5.13–5.16 to be exact.
    """

    head_m: tuple[float, float, float]
    nose_m: tuple[float, float, float]
    lsh_m: tuple[float, float, float]
    rsh_m: tuple[float, float, float]

    def array(self) -> np.ndarray:
        return np.array([self.head_m, self.nose_m, self.lsh_m, self.rsh_m], float)


@dataclass(frozen=True, eq=False)
class Attitude:
    """Body attitude per frame: roll φ, pitch θ, yaw ψ [rad] (n,), ``R_OI`` (n, 3, 3), CM r_OI^I (n, 3) [m]."""

    roll_rad: np.ndarray
    pitch_rad: np.ndarray
    yaw_rad: np.ndarray
    dcm: np.ndarray
    cm_m: np.ndarray


def _unit(v):
    v = np.asarray(v, float)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def attitude_from_markers(head, nose, lsh, rsh, body: BodyMarkers) -> Attitude:
    """Body attitude and CM by the dissertation's procedure, eq. 5.13–5.19.

    head, nose, lsh, rsh: (n, 3) inertial positions [m]. Steps: ψ from the
    inertial head→nose unit vector (5.13); yaw it back (5.14); |θ| from the angle
    to the body-frame head→nose vector (5.15), sign by comparing z (5.16); the
    LSH→RSH vector in yaw–pitched axes (5.17) gives φ (5.18), less its body-frame
    inclination; the CM from the head position (5.19). NaN markers give NaN.
    Exact when the head→nose line is along body x (with a body-z component, roll leaks into
    the yaw of 5.13 by about φ·Δz/Δx; use :func:`attitude_svd` then).
    """
    e_nh = _unit(np.asarray(nose, float) - np.asarray(head, float))
    ref = body.array()
    e_nh_O = _unit(ref[1] - ref[0])
    psi = np.arctan2(e_nh[..., 1], e_nh[..., 0]) - math.atan2(e_nh_O[1], e_nh_O[0])   # 5.13
    e_psi = np.einsum("nij,nj->ni", rot_z(psi), e_nh)                                   # 5.14
    mag = np.arccos(np.clip(np.einsum("ni,i->n", e_psi, e_nh_O), -1.0, 1.0))            # 5.15
    theta = np.where(e_psi[..., 2] > e_nh_O[2], -mag, mag)                               # 5.16
    e_sh = _unit(np.asarray(rsh, float) - np.asarray(lsh, float))
    e_tp = np.einsum("nij,nj->ni", rot_y(theta) @ rot_z(psi), e_sh)                      # 5.17
    e_sh_O = _unit(ref[3] - ref[2])
    phi = np.arctan2(e_tp[..., 2], e_tp[..., 1]) - math.atan2(e_sh_O[2], e_sh_O[1])     # 5.18
    R = dcm_body_from_inertial(phi, theta, psi)
    cm = np.asarray(head, float) - np.einsum("nji,j->ni", R, ref[0])                    # 5.19
    return Attitude(phi, theta, psi, R, cm)


def attitude_svd(markers_I: np.ndarray, body: BodyMarkers) -> Attitude:
    """Least-squares rigid fit (Kabsch) of the body markers: exact for any marker layout.

    markers_I: (n, 4, 3) inertial HEAD, NOSE, LSH, RSH [m]. Frames with a NaN marker give NaN.
    Vectorised over frames (batched SVD).
    """
    ref = body.array()
    P = np.asarray(markers_I, float)
    n = P.shape[0]
    R_all = np.full((n, 3, 3), np.nan)
    cm = np.full((n, 3), np.nan)
    rc = ref.mean(0)
    ok = np.all(np.isfinite(P), axis=(1, 2))
    if ok.any():                                # batched Kabsch: p = R_IO r + cm, R_IO = R_OIᵀ
        pc = P[ok].mean(1)
        H = np.einsum("ki,nkj->nij", ref - rc, P[ok] - pc[:, None, :])
        U, _, Vt = np.linalg.svd(H)
        V, Ut = np.swapaxes(Vt, 1, 2), np.swapaxes(U, 1, 2)
        d = np.sign(np.linalg.det(V @ Ut))
        D = np.zeros((d.size, 3, 3))
        D[:, 0, 0] = D[:, 1, 1] = 1.0
        D[:, 2, 2] = d
        R_IO = V @ D @ Ut
        R_all[ok] = np.swapaxes(R_IO, 1, 2)
        cm[ok] = pc - np.einsum("nij,j->ni", R_IO, rc)
    # 3-2-1 angles from R_OI
    theta = -np.arcsin(np.clip(R_all[:, 0, 2], -1, 1))
    psi = np.arctan2(R_all[:, 0, 1], R_all[:, 0, 0])
    phi = np.arctan2(R_all[:, 1, 2], R_all[:, 2, 2])
    return Attitude(phi, theta, psi, R_all, cm)


def free_flight_mask(head_I: np.ndarray, tether_length_m: float) -> np.ndarray:
    """λ_FF of eq. 5.12 per frame: True while the tether is slack.

    The overhead tether runs along x_I at height ``l`` above the inertial origin
    (z down), so the radial distance from it is sqrt(y² + (l + z)²); free flight
    while that is below l. (The printed eq. 5.12 writes (l − z): that is the same
    test with z measured upward; see docs/decisions.md.)
    """
    L = check_positive("tether_length_m", tether_length_m, "m")
    h = np.asarray(head_I, float)
    r = np.sqrt(h[..., 1] ** 2 + (L + h[..., 2]) ** 2)
    return np.isfinite(r) & (r < L)


def five_point_derivative(y: np.ndarray, dt: float, axis: int = 0) -> np.ndarray:
    """eq. 5.23: ẏ(3) = (−2y(1) − y(2) + y(4) + 2y(5)) / (10 dt); the two samples at each end are NaN."""
    dt = check_positive("dt", dt, "s")
    y = np.moveaxis(np.asarray(y, float), axis, 0)
    out = np.full(y.shape, np.nan)
    if y.shape[0] >= 5:
        out[2:-2] = (-2 * y[:-4] - y[1:-3] + y[3:-1] + 2 * y[4:]) / (10 * dt)
    return np.moveaxis(out, 0, axis)


def advance_ratios(cm_vel_I: np.ndarray, dcm: np.ndarray, half_span_m: float, frequency_hz: float
                   ) -> tuple[np.ndarray, np.ndarray]:
    """eq. 5.20–5.21: J_x = ẋ^O_{O,I} / (R Ω), J_z = ż^O_{O,I} / (R Ω), Ω = 2π f [rad/s].

    The CM velocity relative to the inertial origin is put in body axes (v^O = R_OI v^I).
    """
    R = check_positive("half_span_m", half_span_m, "m")
    om = 2 * math.pi * check_positive("frequency_hz", frequency_hz, "Hz")
    vO = np.einsum("nij,nj->ni", dcm, np.asarray(cm_vel_I, float))
    return vO[:, 0] / (R * om), vO[:, 2] / (R * om)


def angle_uncertainty(marker_accuracy_m: float, distance_m: float) -> float:
    """eq. 5.22 worst-case angle uncertainty [rad]: atan(2ε_m / (l12 − 2ε_m))."""
    e = check_positive("marker_accuracy_m", marker_accuracy_m, "m", allow_zero=True)
    d = check_positive("distance_m", distance_m, "m")
    if d <= 2 * e:
        raise ValueError(f"distance_m = {d:g} m must exceed twice the marker accuracy ({2 * e:g} m)")
    return math.atan(2 * e / (d - 2 * e))


def frequency_uncertainty(driver_uncertainty_rad: float, stroke_rad: float, period_s: float) -> dict:
    """eq. 5.24, read as first-order propagation (see docs/decisions.md).

    Average driver rate over a half stroke φ̇ = stroke / (T/2); each zero crossing
    may shift by ε_φ / φ̇, so the period by ε_T = 2 ε_φ / φ̇; then
    ε_Ω = 2π ε_T / T² [rad/s]. Returns all intermediate values.
    """
    ephi = check_positive("driver_uncertainty_rad", driver_uncertainty_rad, "rad", allow_zero=True)
    stroke = check_positive("stroke_rad", stroke_rad, "rad")
    T = check_positive("period_s", period_s, "s")
    rate = stroke / (T / 2)
    eT = 2 * ephi / rate
    return {"mean_rate_rad_s": rate, "period_uncertainty_s": eT,
            "omega_uncertainty_rad_s": 2 * math.pi * eT / T**2,
            "frequency_uncertainty_hz": eT / T**2}


def blade_element_angles(r_lead_O: np.ndarray, v_lead_O: np.ndarray, cm_forward_speed: np.ndarray,
                         r_frac: float, half_span_m: float, omega_dr_rad_s: float,
                         r_trail_O: np.ndarray | None = None) -> dict:
    """App. D blade-element quantities for one spar marker (body axes, m and m/s).

    α_w = atan(ż/ẋ) of the element velocity (D.12); V_w = |v| (D.10);
    γ_w = |atan((z_lead − z_trail)/(x_lead − x_trail))| (D.14; 0 without a trailing marker);
    included angle φ_w = acos((ẋ_O² + (r R ω)² − V_w²) / (2 ẋ_O r R ω)) (D.15), clipped to [0, π].
    """
    v = np.asarray(v_lead_O, float)
    alpha = np.arctan2(v[:, 2], v[:, 0])
    alpha = (alpha + math.pi / 2) % math.pi - math.pi / 2      # atan, not atan2: |α| ≤ 90°
    V = np.linalg.norm(v, axis=1)
    if r_trail_O is None:
        gamma = np.zeros(len(v))
    else:
        d = np.asarray(r_lead_O, float) - np.asarray(r_trail_O, float)
        gamma = np.abs(np.arctan(d[:, 2] / d[:, 0]))
    u = np.asarray(cm_forward_speed, float)
    flap = r_frac * half_span_m * omega_dr_rad_s
    with np.errstate(invalid="ignore", divide="ignore"):
        cosphi = (u**2 + flap**2 - V**2) / (2 * u * flap)
    inc = np.arccos(np.clip(cosphi, -1.0, 1.0))
    return {"alpha_rad": alpha, "gamma_rad": gamma, "included_rad": inc, "speed_m_s": V}


def pitch_agility_terms(x_m, z_m, gamma_rad, r_frac, J, alpha_rad, included_rad):
    """eq. 5.25–5.26 (Ch. 5 form; see docs/decisions.md for App. D's variant).

    C3 = (x cos γ + z sin γ) · (r/J_t)(2α sin φ + 1)
    C4 = (−z cos γ + x sin γ) · α (1 − (r/J_t) cos φ)
    x, z: element aerodynamic centre relative to the CG in body axes [m];
    r: span station as a fraction of R; J_t advance ratio; α, φ in rad.
    Returns (C3, C4) [m].
    """
    x, z, g = np.asarray(x_m, float), np.asarray(z_m, float), np.asarray(gamma_rad, float)
    a, p, Jt = np.asarray(alpha_rad, float), np.asarray(included_rad, float), np.asarray(J, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        c3 = (x * np.cos(g) + z * np.sin(g)) * (r_frac / Jt) * (2 * a * np.sin(p) + 1)
        c4 = (-z * np.cos(g) + x * np.sin(g)) * a * (1 - (r_frac / Jt) * np.cos(p))
    return c3, c4


def agility_ranges(c_sum: np.ndarray, times_s: np.ndarray, starts_s: np.ndarray) -> np.ndarray:
    """Per-cycle (min, max) of C3 + C4 for each marker: c_sum (n, m) → (n_cycles, m, 2)."""
    c = np.asarray(c_sum, float)
    if c.ndim == 1:
        c = c[:, None]
    t = np.asarray(times_s, float)
    s = np.asarray(starts_s, float)
    out = np.full((len(s) - 1, c.shape[1], 2), np.nan)
    for i in range(len(s) - 1):
        sel = (t >= s[i]) & (t < s[i + 1])
        if sel.any():
            with np.errstate(all="ignore"):
                out[i, :, 0] = np.nanmin(c[sel], axis=0)
                out[i, :, 1] = np.nanmax(c[sel], axis=0)
    return out
