"""Reduced benchtop spar model used by the discrepancy search (SPEC §6 reduced, §11).

A planar chain of rigid links in the rig's y–z plane (y along the spar, z down,
bending φ about +x), driven at the wing root by a prescribed driver angle
φD(t), with a compliant joint (CJ, SPEC §5 bending row of eq. 3.26/3.29) at the
CCM centre, optional Pseudo-Rigid-Body 3R spar joints (eq. 3.28, Table 3.1:
joints at 12.5 %, 47.1 %, 86.4 % of each spar segment, stiffness 3.25, 2.84,
2.95·EI/Ls, damping βs·k) and every candidate omitted effect of
:mod:`solvers.discrepancy.effects` as an extra term (aerodynamic drag by blade
elements, mass-proportional damping, cubic stiffness, neutral-angle offset,
Coulomb friction, root/clamp compliance, driver lag; camera misalignment acts
on the output).

Why a reduced model: a diagnosis runs a few hundred forward simulations
(screening, refits with every nominal parameter re-tuned, held-out checks), on
a 2-core machine; the full DSNM (solvers.dsnm) is the reference engine and this
model is its benchtop bending plane (the LES-only rig of §3.6 flaps in one
plane; twist and sweep of a planar spine are not excited). Decision recorded in
docs/decisions.md.

Equations of motion: Lagrange in absolute link angles θ_i (and a root angle
offset when the clamp is compliant), ``M(u)·ü = Q(u, u̇, t) − Σ m_k J_kᵀ J̇_k u̇``
with M = Σ m_k J_kᵀJ_k + Σ I_k e_k e_kᵀ (k over links, J_k the Jacobian of link
k's centre of mass), integrated by fixed-step RK4 (numba) with the step set
from the highest natural frequency of the linearised chain; with 3R joints by
the IMEX scheme ARS(2,2,2), their stiff stiffness-proportional damping implicit. The periodic
steady state is reached by integrating whole cycles from a warm start until
the cycle-to-cycle change of every marker is below a tolerance (eq. 3.31 idea).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

try:  # numba is a project dependency; fall back to Python only if it is broken
    from numba import njit
except Exception:  # pragma: no cover
    def njit(*a, **k):
        if a and callable(a[0]):
            return a[0]
        return lambda f: f

from geometry.validate import check_finite, check_positive, check_range

__all__ = ["BenchtopRig", "Driver", "ModelParams", "ReducedModel", "Simulation", "NOMINAL_PARAM_NAMES"]

#: the nominal parameters a calibration re-tunes (SPEC §7 eq. 3.32–3.33, CJ row)
NOMINAL_PARAM_NAMES = ("ks_nm_per_rad", "ka_rel", "phi_sc_rad", "beta_c_s")

# PRB 3R (Table 3.1): joint stations (fraction of segment) and stiffness coefficients on EI/Ls
_PRB_STATIONS = (0.125, 0.471, 0.864)
_PRB_COEFFS = (3.25, 2.84, 2.95)

# joint kinds
_J_BASE, _J_CJ, _J_SPAR = 0, 1, 2


@dataclass(frozen=True)
class BenchtopRig:
    """The benchtop rig (SPEC §2, §3.6, rig/1 of §10), SI units.

    spar_length_m: wing root to tip (0.5 m); spar_diameter_m (Ø4 mm);
    spar_modulus_pa (134 GPa nominal, SPEC §2); spar_density_kg_m3 (1600);
    ccm_center_frac, ccm_length_m, ccm_mass_kg: the CCM (CSA-40: 0.40, 114.3 mm,
    14.2 g, Table 3.3); markers: label → distance from the wing root along the
    spar (m); driver_marker: label of the marker on the driver arm used with
    ``WR`` for the driver angle; gravity_m_s2 (+z down); air_density_kg_m3.
    """

    spar_length_m: float = 0.5
    spar_diameter_m: float = 0.004
    spar_modulus_pa: float = 134e9
    spar_density_kg_m3: float = 1600.0
    ccm_center_frac: float = 0.40
    ccm_length_m: float = 0.1143
    ccm_mass_kg: float = 0.0142
    ccm_width_m: float = 0.0127
    markers: tuple[tuple[str, float], ...] = (("S100", 0.10), ("S250", 0.25),
                                             ("S330", 0.33), ("S420", 0.42), ("S500", 0.50))
    gravity_m_s2: float = 9.81
    air_density_kg_m3: float = 1.2

    def __post_init__(self) -> None:
        check_positive("spar_length_m", self.spar_length_m, "m")
        check_range("spar_diameter_m", self.spar_diameter_m, 1e-4, 0.05, "m")
        check_range("spar_modulus_pa", self.spar_modulus_pa, 1e8, 1e12, "Pa")
        check_positive("spar_density_kg_m3", self.spar_density_kg_m3, "kg/m³")
        check_range("ccm_center_frac", self.ccm_center_frac, 0.05, 0.95)
        check_positive("ccm_length_m", self.ccm_length_m, "m", allow_zero=True)
        check_positive("ccm_mass_kg", self.ccm_mass_kg, "kg", allow_zero=True)
        check_finite("gravity_m_s2", self.gravity_m_s2)
        c = self.ccm_center_frac * self.spar_length_m
        if c - self.ccm_length_m / 2 <= 0.01 or c + self.ccm_length_m / 2 >= self.spar_length_m - 0.01:
            raise ValueError(f"ccm_center_frac = {self.ccm_center_frac} with ccm_length_m = {self.ccm_length_m} "
                             f"puts the CCM within 10 mm of a spar end; allowed: inside (0.01, L-0.01) m")
        for name, d in self.markers:
            check_range(f"markers[{name}]", d, 0.0, self.spar_length_m, "m")

    @property
    def marker_names(self) -> tuple[str, ...]:
        return tuple(n for n, _ in self.markers)

    @property
    def marker_distances_m(self) -> np.ndarray:
        return np.array([d for _, d in self.markers], dtype=float)


@dataclass(frozen=True)
class ModelParams:
    """Every parameter of the reduced model, SI units. Defaults = "effect absent".

    Nominal (calibrated) parameters: ks_nm_per_rad (CJ kφφ), ka_rel (relative
    post-contact stiffness), phi_sc_rad (contact angle, sign = side),
    beta_c_s (CJ stiffness-proportional damping, s), beta_s_s (3R spar damping).
    Effect parameters (0 = absent): spar_flex (E_nominal/E_s, 0 = rigid spar),
    drag_cd (blade-element drag coefficient on the spar, normal flow),
    mass_damping_1_s (Rayleigh mass coefficient α, 1/s, absolute velocities),
    stiffness_cubic_1_rad2 (κ: kφφ·(1 + κ q²); >0 hardening, <0 softening),
    neutral_offset_rad (spring zero and contact angle shifted by q0),
    friction_nm (Coulomb torque at the CJ, regularised by tanh(q̇/0.2 rad/s)),
    clamp_compliance_rad_per_nm (1/k of a root spring between driver and spar),
    driver_lag_s (the spar root follows φD(t − τ)),
    camera_yaw_rad / camera_pitch_rad (recorded frame rotated about z / y).
    """

    ks_nm_per_rad: float = 1.7
    ka_rel: float = 3.88
    phi_sc_rad: float = math.radians(-4.0)
    beta_c_s: float = 0.0028
    beta_s_s: float = 0.0014
    spar_flex: float = 0.0
    drag_cd: float = 0.0
    mass_damping_1_s: float = 0.0
    stiffness_cubic_1_rad2: float = 0.0
    neutral_offset_rad: float = 0.0
    friction_nm: float = 0.0
    clamp_compliance_rad_per_nm: float = 0.0
    driver_lag_s: float = 0.0
    camera_yaw_rad: float = 0.0
    camera_pitch_rad: float = 0.0

    def __post_init__(self) -> None:
        for k, v in self.__dict__.items():
            check_finite(k, v)
        check_range("ks_nm_per_rad", self.ks_nm_per_rad, 0.05, 100.0, "N·m/rad")
        check_range("ka_rel", self.ka_rel, -0.9, 50.0)
        if self.phi_sc_rad == 0.0:
            raise ValueError("phi_sc_rad = 0 is not allowed: its sign says on which side contact happens")
        check_range("phi_sc_rad", self.phi_sc_rad, -math.pi / 2, math.pi / 2, "rad")
        check_range("beta_c_s", self.beta_c_s, 0.0, 0.1, "s")
        check_range("beta_s_s", self.beta_s_s, 0.0, 0.1, "s")
        check_range("spar_flex", self.spar_flex, 0.0, 20.0)
        check_range("drag_cd", self.drag_cd, 0.0, 20.0)
        check_range("mass_damping_1_s", self.mass_damping_1_s, 0.0, 200.0, "1/s")
        check_range("stiffness_cubic_1_rad2", self.stiffness_cubic_1_rad2, -20.0, 20.0, "1/rad²")
        check_range("friction_nm", self.friction_nm, 0.0, 1.0, "N·m")
        check_range("clamp_compliance_rad_per_nm", self.clamp_compliance_rad_per_nm, 0.0, 1.0, "rad/(N·m)")
        check_range("driver_lag_s", self.driver_lag_s, -0.05, 0.05, "s")

    def with_values(self, **kw: float) -> "ModelParams":
        return replace(self, **{k: float(v) for k, v in kw.items()})

    def to_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass(frozen=True)
class Simulation:
    """One steady cycle of the reduced model.

    phase: (K,) normalised time in [0, 1) (0 = the driver's mid-upstroke crossing);
    markers_m: (K, M, 3) marker positions in the recorded frame (m);
    cj_angle_rad: (K,) CJ bending angle; driver_rad: (K,) φD; cycles_run: int;
    converged: steady-state rule met.
    """

    phase: np.ndarray
    markers_m: np.ndarray
    cj_angle_rad: np.ndarray
    driver_rad: np.ndarray
    cycles_run: int
    converged: bool


# --------------------------------------------------------------------------- chain assembly
@dataclass(frozen=True)
class _Chain:
    s0: np.ndarray        # (n,) start of each link along the span (m)
    length: np.ndarray    # (n,) link length (m)
    mass: np.ndarray      # (n,) kg
    com: np.ndarray       # (n,) COM distance from the link start (m)
    inertia: np.ndarray   # (n,) about the COM (kg m²)
    jkind: np.ndarray     # (n,) kind of the joint at the start of link i
    jk: np.ndarray        # (n,) linear stiffness of spar joints (N m/rad)
    drag_link: np.ndarray  # (nd,) link of each drag station
    drag_s: np.ndarray     # (nd,) distance of the station from its link start
    drag_w: np.ndarray     # (nd,) width × length of the station (m²)
    marker_link: np.ndarray
    marker_s: np.ndarray
    cj_index: int
    Cm: np.ndarray         # (n, n) Σ_k m_k a_ki a_kj (kg m²)
    gm: np.ndarray         # (n,) Σ_k m_k a_ki (kg m)


def _build_chain(rig: BenchtopRig, flexible: bool) -> _Chain:
    L = rig.spar_length_m
    c = rig.ccm_center_frac * L
    a, b = c - rig.ccm_length_m / 2, c + rig.ccm_length_m / 2
    lam_spar = rig.spar_density_kg_m3 * math.pi * rig.spar_diameter_m ** 2 / 4
    lam_ccm = rig.ccm_mass_kg / rig.ccm_length_m if rig.ccm_length_m > 0 else 0.0
    EI = rig.spar_modulus_pa * math.pi * rig.spar_diameter_m ** 4 / 64
    # joint stations along the span with their kinds
    joints = [(0.0, _J_BASE, 0.0), (c, _J_CJ, 0.0)]
    if flexible:
        for lo, hi in ((0.0, a), (b, L)):
            Ls = hi - lo
            for frac, coef in zip(_PRB_STATIONS, _PRB_COEFFS):
                joints.append((lo + frac * Ls, _J_SPAR, coef * EI / Ls))
    joints.sort(key=lambda j: j[0])
    starts = np.array([j[0] for j in joints])
    ends = np.append(starts[1:], L)
    pieces = [(0.0, a, lam_spar), (a, b, lam_ccm), (b, L, lam_spar)]
    n = len(starts)
    mass, com, inertia = np.zeros(n), np.zeros(n), np.zeros(n)
    for i in range(n):
        m = mom1 = mom2 = 0.0
        for lo, hi, lam in pieces:
            lo2, hi2 = max(lo, starts[i]), min(hi, ends[i])
            if hi2 <= lo2:
                continue
            u0, u1 = lo2 - starts[i], hi2 - starts[i]
            m += lam * (u1 - u0)
            mom1 += lam * (u1 ** 2 - u0 ** 2) / 2
            mom2 += lam * (u1 ** 3 - u0 ** 3) / 3
        mass[i] = m
        com[i] = mom1 / m
        inertia[i] = mom2 - m * com[i] ** 2 + m * (rig.spar_diameter_m ** 2) / 16  # + tiny rod section term
    # drag stations: 4 per link on its spar portions (the CCM block is left out: the
    # effect is drag on spar segments, SPEC §11)
    dl, ds, dw = [], [], []
    for i in range(n):
        for lo, hi, lam in (pieces[0], pieces[2]):
            lo2, hi2 = max(lo, starts[i]), min(hi, ends[i])
            if hi2 <= lo2:
                continue
            h = (hi2 - lo2) / 4
            for q in range(4):
                dl.append(i)
                ds.append(lo2 + (q + 0.5) * h - starts[i])
                dw.append(rig.spar_diameter_m * h)
    dist = rig.marker_distances_m
    mlink = np.searchsorted(starts, dist, side="right") - 1
    mlink = np.clip(mlink, 0, n - 1)
    lengths = ends - starts
    Cm = np.zeros((n, n))
    gm = np.zeros(n)
    for k in range(n):
        a = np.where(np.arange(n) < k, lengths, 0.0)
        a[k] = com[k]
        Cm += mass[k] * np.outer(a, a)
        gm += mass[k] * a
    return _Chain(starts, lengths, mass, com, inertia,
                  np.array([j[1] for j in joints], dtype=np.int64), np.array([j[2] for j in joints]),
                  np.array(dl, dtype=np.int64), np.array(ds), np.array(dw),
                  mlink.astype(np.int64), dist - starts[mlink], int([j[1] for j in joints].index(_J_CJ)), Cm, gm)


# --------------------------------------------------------------------------- numba kernel
@njit(cache=True)
def _driver(t, dc, da, db, omega, lag):
    """φD and its two derivatives at t − lag: Fourier series c + Σ a_h cos hωt + b_h sin hωt."""
    tt = t - lag
    ph, dph, ddph = dc, 0.0, 0.0
    for h in range(da.shape[0]):
        w = (h + 1) * omega
        ch, sh = math.cos(w * tt), math.sin(w * tt)
        ph += da[h] * ch + db[h] * sh
        dph += w * (-da[h] * sh + db[h] * ch)
        ddph += -w * w * (da[h] * ch + db[h] * sh)
    return ph, dph, ddph


@njit(cache=True)
def _accel(t, x, p, chain_len, Cm, gm, chain_inertia, jkind, jk,
           drag_link, drag_s, drag_w, dc, da, db, omega, g, rho, skip_spar_damping=False):
    """ẍ of the free coordinates. x = [θ_0..θ_{n-1}, θ̇...]; θ_0 is free only with clamp compliance.

    p = [ks, ka, phi_sc, beta_c, beta_s, drag_cd, alpha, kappa, q0, friction, clamp_c, lag, spar_flex]
    """
    n = chain_len.shape[0]
    th = x[:n]
    om = x[n:]
    ks, ka, phisc, betac, betas = p[0], p[1], p[2], p[3], p[4]
    cd, alpha, kappa, q0, fric, cc, lag, flex = p[5], p[6], p[7], p[8], p[9], p[10], p[11], p[12]
    phd, dphd, ddphd = _driver(t, dc, da, db, omega, lag)
    free0 = cc > 0.0
    ct = np.cos(th)
    st = np.sin(th)
    # M_ij = Cm_ij cos(θi − θj) + I_i δij, velocity term h_i = Σ_j Cm_ij sin(θi − θj) θ̇j²,
    # gravity Q_i = g cos θi Σ_k m_k a_ki (Cm, gm precomputed from the link geometry)
    M = np.empty((n, n))
    h = np.zeros(n)
    Q = np.empty(n)
    for i in range(n):
        for j in range(n):
            cij = ct[i] * ct[j] + st[i] * st[j]
            sij = st[i] * ct[j] - ct[i] * st[j]
            M[i, j] = Cm[i, j] * cij
            h[i] += Cm[i, j] * sij * om[j] * om[j]
        M[i, i] += chain_inertia[i]
        Q[i] = g * gm[i] * ct[i]
    # mass-proportional damping: Q = −α M θ̇ (absolute velocities)
    if alpha != 0.0:
        for i in range(n):
            s = 0.0
            for j in range(n):
                s += M[i, j] * om[j]
            Q[i] -= alpha * s
    # joint torques
    for jn in range(n):
        if jkind[jn] == 0:
            if not free0:
                continue
            q = th[0] - phd
            qd = om[0] - dphd
            kb = 1.0 / cc
            T = kb * q + betas * kb * qd
            Q[0] -= T
            continue
        q = th[jn] - th[jn - 1]
        qd = om[jn] - om[jn - 1]
        if jkind[jn] == 1:
            qe = q - q0
            contact = (qe / phisc - 1.0) > 0.0
            keff = ks * (1.0 + 3.0 * kappa * qe * qe)
            T = ks * qe + kappa * ks * qe * qe * qe
            if contact:
                T += ka * ks * (qe - phisc)
                keff += ka * ks
            T += betac * abs(keff) * qd
            if fric != 0.0:
                T += fric * math.tanh(qd / 0.2)
        else:
            k = jk[jn] / flex
            T = k * q
            if not skip_spar_damping:
                T += betas * k * qd
        Q[jn] -= T
        Q[jn - 1] += T
    # blade-element drag on spar stations: f = −½ρ Cd w |vn| vn along the link normal
    if cd != 0.0:
        for d in range(drag_link.shape[0]):
            k = drag_link[d]
            vy = 0.0
            vz = 0.0
            for j in range(k):
                vy += -chain_len[j] * st[j] * om[j]
                vz += chain_len[j] * ct[j] * om[j]
            vy += -drag_s[d] * st[k] * om[k]
            vz += drag_s[d] * ct[k] * om[k]
            vn = -st[k] * vy + ct[k] * vz
            f = -0.5 * rho * cd * drag_w[d] * abs(vn) * vn
            fy = -st[k] * f
            fz = ct[k] * f
            for j in range(k):
                Q[j] += chain_len[j] * (-st[j] * fy + ct[j] * fz)
            Q[k] += drag_s[d] * (-st[k] * fy + ct[k] * fz)
    rhs = Q - h
    acc = np.zeros(n)
    if free0:
        acc[:] = np.linalg.solve(M, rhs)
    else:
        # θ0 prescribed: move its column to the right-hand side
        r = rhs[1:] - M[1:, 0] * ddphd
        acc[1:] = np.linalg.solve(M[1:, 1:], r)
        acc[0] = ddphd
    return acc, phd, dphd


@njit(cache=True)
def _spar_damping_matrix(n, p, jkind, jk):
    """C (n×n) of the 3R joints' stiffness-proportional damping in absolute angles: Σ βs k_j d_j d_jᵀ."""
    C = np.zeros((n, n))
    for j in range(1, n):
        if jkind[j] == 2:
            c = p[4] * jk[j] / p[12]
            C[j, j] += c
            C[j - 1, j - 1] += c
            C[j, j - 1] -= c
            C[j - 1, j] -= c
    return C


@njit(cache=True)
def _mass(th, Cm, inertia):
    n = th.shape[0]
    M = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            M[i, j] = Cm[i, j] * math.cos(th[i] - th[j])
        M[i, i] += inertia[i]
    return M


@njit(cache=True)
def _run_imex(x0, t0, n_cycles, steps_per_cycle, out_every, p, chain_len, Cm, gm, chain_inertia, jkind, jk,
              drag_link, drag_s, drag_w, dc, da, db, omega, g, rho):
    """IMEX ARS(2,2,2) for the 3R chain: the joints' stiffness-proportional damping (the stiff,
    overdamped part: βs·k/I ~ 1e5 1/s for the short tip link) implicit, everything else explicit.
    Second order, L-stable implicit part; Ascher, Ruuth & Spiteri (1997)."""
    n = chain_len.shape[0]
    period = 2.0 * math.pi / omega
    dt = period / steps_per_cycle
    gam = 1.0 - 1.0 / math.sqrt(2.0)
    dlt = 1.0 - 1.0 / (2.0 * gam)
    n_out = n_cycles * (steps_per_cycle // out_every)
    hist = np.zeros((n_out, n))
    x = x0.copy()
    free0 = p[10] > 0.0
    f0 = 0 if free0 else 1
    C = _spar_damping_matrix(n, p, jkind, jk)
    t = t0
    io = 0
    Y2 = np.zeros(2 * n)
    Y3 = np.zeros(2 * n)
    for c in range(n_cycles):
        for s in range(steps_per_cycle):
            if s % out_every == 0:
                hist[io, :] = x[:n]
                io += 1
            # stage 1 (explicit)
            a1, _, _ = _accel(t, x, p, chain_len, Cm, gm, chain_inertia, jkind, jk, drag_link, drag_s, drag_w,
                              dc, da, db, omega, g, rho, True)
            # stage 2: θ explicit, ω implicit in the damping
            t2 = t + gam * dt
            for i in range(n):
                Y2[i] = x[i] + gam * dt * x[n + i]
            R = np.empty(n)
            for i in range(n):
                R[i] = x[n + i] + gam * dt * a1[i]
            ph2, dph2, _ = _driver(t2, dc, da, db, omega, p[11])
            if not free0:
                Y2[0] = ph2
            M2 = _mass(Y2[:n], Cm, chain_inertia)
            Af = M2[f0:, f0:] + gam * dt * C[f0:, f0:]
            b = np.ascontiguousarray(M2[f0:, f0:]) @ np.ascontiguousarray(R[f0:])
            if not free0:
                b -= gam * dt * C[f0:, 0] * dph2
            wf = np.linalg.solve(Af, b)
            for i in range(f0, n):
                Y2[n + i] = wf[i - f0]
            if not free0:
                Y2[n] = dph2
            g2 = np.zeros(n)
            for i in range(f0, n):
                g2[i] = (Y2[n + i] - R[i]) / (gam * dt)
            a2, _, _ = _accel(t2, Y2, p, chain_len, Cm, gm, chain_inertia, jkind, jk, drag_link, drag_s, drag_w,
                              dc, da, db, omega, g, rho, True)
            # stage 3
            t3 = t + dt
            for i in range(n):
                Y3[i] = x[i] + dt * (dlt * x[n + i] + (1.0 - dlt) * Y2[n + i])
            for i in range(n):
                R[i] = x[n + i] + dt * (dlt * a1[i] + (1.0 - dlt) * a2[i]) + dt * (1.0 - gam) * g2[i]
            ph3, dph3, _ = _driver(t3, dc, da, db, omega, p[11])
            if not free0:
                Y3[0] = ph3
            M3 = _mass(Y3[:n], Cm, chain_inertia)
            Af = M3[f0:, f0:] + gam * dt * C[f0:, f0:]
            b = np.ascontiguousarray(M3[f0:, f0:]) @ np.ascontiguousarray(R[f0:])
            if not free0:
                b -= gam * dt * C[f0:, 0] * dph3
            wf = np.linalg.solve(Af, b)
            for i in range(f0, n):
                Y3[n + i] = wf[i - f0]
            if not free0:
                Y3[n] = dph3
            for i in range(2 * n):
                x[i] = Y3[i]
            t = t3
    return hist, x


@njit(cache=True)
def _run(x0, t0, n_cycles, steps_per_cycle, out_every, p, chain_len, Cm, gm,
         chain_inertia, jkind, jk, drag_link, drag_s, drag_w, dc, da, db, omega, g, rho):
    """RK4 over n_cycles; returns the angle history sampled every out_every steps, and the final state."""
    n = chain_len.shape[0]
    period = 2.0 * math.pi / omega
    dt = period / steps_per_cycle
    n_out = n_cycles * (steps_per_cycle // out_every)
    hist = np.zeros((n_out, n))
    x = x0.copy()
    free0 = p[10] > 0.0
    t = t0
    io = 0
    y = np.zeros(2 * n)
    for c in range(n_cycles):
        for s in range(steps_per_cycle):
            if s % out_every == 0:
                hist[io, :] = x[:n]
                io += 1
            k1 = np.zeros(2 * n)
            k2 = np.zeros(2 * n)
            k3 = np.zeros(2 * n)
            k4 = np.zeros(2 * n)
            a, ph, dph = _accel(t, x, p, chain_len, Cm, gm, chain_inertia, jkind, jk,
                                drag_link, drag_s, drag_w, dc, da, db, omega, g, rho)
            k1[:n] = x[n:]
            k1[n:] = a
            for i in range(2 * n):
                y[i] = x[i] + 0.5 * dt * k1[i]
            a, ph, dph = _accel(t + 0.5 * dt, y, p, chain_len, Cm, gm, chain_inertia, jkind,
                                jk, drag_link, drag_s, drag_w, dc, da, db, omega, g, rho)
            k2[:n] = y[n:]
            k2[n:] = a
            for i in range(2 * n):
                y[i] = x[i] + 0.5 * dt * k2[i]
            a, ph, dph = _accel(t + 0.5 * dt, y, p, chain_len, Cm, gm, chain_inertia, jkind,
                                jk, drag_link, drag_s, drag_w, dc, da, db, omega, g, rho)
            k3[:n] = y[n:]
            k3[n:] = a
            for i in range(2 * n):
                y[i] = x[i] + dt * k3[i]
            a, ph, dph = _accel(t + dt, y, p, chain_len, Cm, gm, chain_inertia, jkind,
                                jk, drag_link, drag_s, drag_w, dc, da, db, omega, g, rho)
            k4[:n] = y[n:]
            k4[n:] = a
            for i in range(2 * n):
                x[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            t += dt
            if not free0:
                phd, dphd, _ = _driver(t, dc, da, db, omega, p[11])
                x[0] = phd
                x[n] = dphd
    return hist, x


# --------------------------------------------------------------------------- public model
@dataclass(frozen=True)
class Driver:
    """Periodic driver angle φD(t) = c + Σ_h a_h cos(hωt) + b_h sin(hωt) (rad), t = 0 at mid-upstroke."""

    frequency_hz: float
    c_rad: float
    a_rad: tuple[float, ...]
    b_rad: tuple[float, ...]

    @classmethod
    def sinusoid(cls, frequency_hz: float = 4.3, amplitude_rad: float = math.radians(28.0),
                 centre_rad: float = math.radians(-5.0)) -> "Driver":
        """φD = c − A·sin(ωt + t0) with t0 set so that φD crosses 0 moving upward (decreasing) at t = 0."""
        check_positive("frequency_hz", frequency_hz, "Hz")
        check_range("amplitude_rad", amplitude_rad, 1e-3, 1.5, "rad")
        if abs(centre_rad) >= amplitude_rad:
            raise ValueError(f"centre_rad = {centre_rad} must be smaller in size than amplitude_rad = "
                             f"{amplitude_rad} so that the driver crosses the horizontal plane")
        # c − A sin(ωt + s) = 0 at t=0 with derivative < 0: sin s = c/A, cos s > 0
        s = math.asin(centre_rad / amplitude_rad)
        # −A sin(ωt + s) = −A cos s sin ωt − A sin s cos ωt
        return cls(frequency_hz, centre_rad, (-amplitude_rad * math.sin(s),), (-amplitude_rad * math.cos(s),))

    @classmethod
    def from_fourier(cls, series, dc: float = 0.0, da1: float = 0.0, db1: float = 0.0) -> "Driver":
        """From a kinematics ``FourierSeries`` (t0 = 0 at phase A), plus first-harmonic corrections (rad)."""
        a = np.asarray(series.a, float)
        b = np.asarray(series.b, float)
        if abs(getattr(series, "t0_s", 0.0)) > 0:
            raise ValueError("driver FourierSeries must have t0_s = 0 (time from phase A)")
        aa = a[1:].copy()
        bb = b[1:].copy()
        if aa.size == 0:
            aa, bb = np.zeros(1), np.zeros(1)
        aa[0] += da1
        bb[0] += db1
        return cls(float(series.frequency_hz), float(a[0] + dc), tuple(aa.tolist()), tuple(bb.tolist()))

    def corrected(self, dc: float = 0.0, da1: float = 0.0, db1: float = 0.0) -> "Driver":
        """This driver with its centre and first harmonic shifted (rad)."""
        if dc == 0 and da1 == 0 and db1 == 0:
            return self
        a = list(self.a_rad)
        b = list(self.b_rad)
        a[0] += da1
        b[0] += db1
        return Driver(self.frequency_hz, self.c_rad + dc, tuple(a), tuple(b))

    def __call__(self, t: np.ndarray) -> np.ndarray:
        w = 2 * math.pi * self.frequency_hz
        t = np.asarray(t, float)
        out = np.full_like(t, self.c_rad)
        for h, (a, b) in enumerate(zip(self.a_rad, self.b_rad), start=1):
            out += a * np.cos(h * w * t) + b * np.sin(h * w * t)
        return out


class ReducedModel:
    """The reduced benchtop model for one rig and driver; call :meth:`simulate`.

    ``simulate(params, samples_per_cycle=64)`` returns the steady cycle as
    :class:`Simulation` (markers in the recorded frame). Warm starts: the last
    periodic state of each chain variant is kept, so repeated calls with nearby
    parameters converge in two or three cycles.
    """

    def __init__(self, rig: BenchtopRig, driver: Driver, *, steady_tol_m: float = 2e-6, max_cycles: int = 30):
        self.rig = rig
        self.driver = driver
        self.steady_tol_m = float(steady_tol_m)
        self.max_cycles = int(max_cycles)
        self._chains = {False: _build_chain(rig, False), True: _build_chain(rig, True)}
        self._warm: dict = {}
        self._step_cache: dict = {}
        self.n_simulations = 0

    def _steps(self, chain: _Chain, p: ModelParams, samples: int) -> int:
        """RK4 steps per cycle from the eigenvalues of the chain linearised about the straight spar.

        λ of [[0, I], [−M⁻¹K, −M⁻¹C]] with post-contact CJ stiffness, C from the
        stiffness-proportional damping and the friction regularisation; dt = 2.2/max|λ|
        (RK4's stability boundary is at |λ·dt| ≈ 2.8 on both axes), and ω·dt ≤ 0.25 for
        the oscillating modes so results do not depend on the output sampling.
        """
        n = chain.length.shape[0]
        imex = bool(np.any(chain.jkind == _J_SPAR))
        key = (bool(p.spar_flex > 0), float(chain.jk.sum()), p.ks_nm_per_rad, p.ka_rel, p.stiffness_cubic_1_rad2, p.spar_flex,
               p.clamp_compliance_rad_per_nm, p.beta_c_s, p.beta_s_s, p.friction_nm, samples)
        hit = self._step_cache.get(key)
        if hit is not None:
            return hit
        M = np.zeros((n, n))
        for k in range(n):
            a = np.where(np.arange(n) < k, chain.length, 0.0)
            a[k] = chain.com[k]
            M += chain.mass[k] * np.outer(a, a)
            M[k, k] += chain.inertia[k]
        K = np.zeros((n, n))
        C = np.zeros((n, n))
        for j in range(n):
            if chain.jkind[j] == _J_BASE:
                if p.clamp_compliance_rad_per_nm <= 0:
                    continue
                kj, cj = 1 / p.clamp_compliance_rad_per_nm, p.beta_s_s / p.clamp_compliance_rad_per_nm
            elif chain.jkind[j] == _J_CJ:
                kj = p.ks_nm_per_rad * (1 + max(p.ka_rel, 0) + 1.5 * abs(p.stiffness_cubic_1_rad2))
                cj = p.beta_c_s * kj + p.friction_nm / 0.2
            else:
                kj = chain.jk[j] / max(p.spar_flex, 1e-9)
                cj = 0.0 if imex else p.beta_s_s * kj  # implicit in the IMEX scheme
            idx = [j] if j == 0 else [j - 1, j]
            sgn = [1.0] if j == 0 else [-1.0, 1.0]
            for a_, sa in zip(idx, sgn):
                for b_, sb in zip(idx, sgn):
                    K[a_, b_] += sa * sb * kj
                    C[a_, b_] += sa * sb * cj
        free = slice(0, n) if p.clamp_compliance_rad_per_nm > 0 else slice(1, n)
        Mf, Kf, Cf = M[free, free], K[free, free], C[free, free]
        m = Mf.shape[0]
        Minv = np.linalg.inv(Mf)
        A = np.block([[np.zeros((m, m)), np.eye(m)], [-Minv @ Kf, -Minv @ Cf]])
        ev = np.linalg.eigvals(A)
        lam = np.max(np.abs(ev))
        osc = np.max(np.abs(ev.imag))
        if imex:
            # ARS(2,2,2) with the 3R damping implicit: ω_max·dt ≤ 1 keeps the markers within
            # ~0.02 mm of an RK4 reference (tested at the nominal spar)
            dt = 1.0 / max(lam, 1.0)
        else:
            # stability (RK4: |λ dt| < 2.8) and accuracy of the oscillating modes (ω dt ≤ 0.25)
            dt = min(2.2 / max(lam, 1.0), 0.25 / max(osc, 1.0))
        T = 1.0 / self.driver.frequency_hz
        # steps are a multiple of 256 so that runs at different output samplings (dividing
        # 256) share the time step — the truth and the fitted model integrate alike
        base = math.lcm(256, int(samples))
        steps = max(int(math.ceil(T / dt / base)) * base, base)
        self._step_cache[key] = steps
        return steps

    def simulate(self, params: ModelParams, samples_per_cycle: int = 64, driver: "Driver | None" = None
                 ) -> Simulation:
        """The steady cycle for ``params`` (and ``driver``, default the model's)."""
        flexible = params.spar_flex > 0
        ch = self._chains[flexible]
        n = ch.length.shape[0]
        user_params = params
        if flexible and params.clamp_compliance_rad_per_nm > 0:
            # With 3R joints the clamp spring is put in series with the first 3R joint (12.5 % of the
            # inboard segment, ~18 mm out): the 0.4 g piece between them would otherwise be a free
            # link between two stiff springs (~1e5 rad/s). The rotation point moves 18 mm outboard
            # (≈ 4 % of the clamp's effect at the tip); recorded in docs/decisions.md.
            j1 = int(np.flatnonzero(ch.jkind == _J_SPAR)[0])
            jk = ch.jk.copy()
            k1 = jk[j1] / params.spar_flex
            jk[j1] = params.spar_flex / (params.clamp_compliance_rad_per_nm + 1.0 / k1)
            ch = replace(ch, jk=jk)
            params = params.with_values(clamp_compliance_rad_per_nm=0.0)
        steps = self._steps(ch, params, samples_per_cycle)
        out_every = steps // samples_per_cycle
        d = self.driver if driver is None else driver
        omega = 2 * math.pi * d.frequency_hz
        pv = np.array([params.ks_nm_per_rad, params.ka_rel, params.phi_sc_rad, params.beta_c_s, params.beta_s_s,
                       params.drag_cd, params.mass_damping_1_s, params.stiffness_cubic_1_rad2,
                       params.neutral_offset_rad, params.friction_nm, params.clamp_compliance_rad_per_nm,
                       params.driver_lag_s, max(params.spar_flex, 1e-9)])
        da, db = np.array(d.a_rad, float), np.array(d.b_rad, float)
        key = flexible
        x0 = self._warm.get(key)
        ph0, dph0, _ = _driver(0.0, d.c_rad, da, db, omega, params.driver_lag_s)
        if x0 is None:
            x0 = np.concatenate([np.full(n, ph0), np.full(n, dph0)])
        x0 = x0.copy()
        if params.clamp_compliance_rad_per_nm <= 0:
            x0[0], x0[n] = ph0, dph0
        prev = None
        prev_diff = float("inf")
        converged = False
        cycles = 0
        x = x0
        args = (pv, ch.length, ch.Cm, ch.gm, ch.inertia, ch.jkind, ch.jk, ch.drag_link, ch.drag_s,
                ch.drag_w, d.c_rad, da, db, omega, self.rig.gravity_m_s2, self.rig.air_density_kg_m3)
        x_start = x.copy()
        cold = np.concatenate([np.full(n, ph0), np.full(n, dph0)])
        for attempt in range(3):
            ok_run = True
            while cycles < self.max_cycles:
                try:
                    hist, x = (_run_imex if flexible else _run)(x, 0.0, 1, steps, out_every, *args)
                except np.linalg.LinAlgError:
                    ok_run = False
                    break
                if not np.all(np.isfinite(x)):
                    ok_run = False
                    break
                cycles += 1
                mk = self._markers(ch, hist)
                if prev is not None:
                    diff = float(np.max(np.abs(mk - prev)))
                    # steady: below the tolerance, or a µm-level wander that no longer decays (contact with a
                    # lightly damped mode can leave a tiny non-periodic part; eq. 3.31 asks only for 0.5 mm)
                    if cycles >= 3 and (diff < self.steady_tol_m or
                                        (cycles >= 6 and diff < 1e-5 and diff > 0.7 * prev_diff)):
                        converged = True
                        break
                    prev_diff = diff
                prev = mk
            if ok_run:
                break
            # numerical blow-up (a stiff corner of the parameter space): halve the step, start cold
            steps *= 2
            out_every = steps // samples_per_cycle
            x, prev, prev_diff, cycles = cold.copy(), None, float("inf"), 0
            self._warm.pop(key, None)
        else:
            raise FloatingPointError(f"reduced model diverged for {user_params} even at {steps // 2} steps per cycle")
        self.n_simulations += 1
        if converged and np.all(np.isfinite(x)):
            self._warm[key] = x.copy()
        phase = np.arange(samples_per_cycle) / samples_per_cycle
        t = phase / d.frequency_hz
        mk = self._camera(mk, params)
        return Simulation(phase, mk, hist[:, ch.cj_index] - hist[:, ch.cj_index - 1], d(t), cycles, converged)

    @staticmethod
    def _camera(mk: np.ndarray, p: ModelParams) -> np.ndarray:
        """Recorded frame rotated about z (yaw γ) then y (pitch β) relative to the rig frame."""
        if p.camera_yaw_rad == 0 and p.camera_pitch_rad == 0:
            return mk
        cg, sg = math.cos(p.camera_yaw_rad), math.sin(p.camera_yaw_rad)
        cb, sb = math.cos(p.camera_pitch_rad), math.sin(p.camera_pitch_rad)
        Rz = np.array([[cg, -sg, 0], [sg, cg, 0], [0, 0, 1.0]])
        Ry = np.array([[cb, 0, sb], [0, 1.0, 0], [-sb, 0, cb]])
        R = Ry @ Rz
        return mk @ R.T

    def _markers(self, ch: _Chain, hist: np.ndarray) -> np.ndarray:
        """(K, M, 3) marker positions from the link angles (markers on the spar axis, x = 0)."""
        K = hist.shape[0]
        c, s = np.cos(hist), np.sin(hist)
        # joint positions
        jy = np.zeros((K, ch.length.shape[0] + 1))
        jz = np.zeros_like(jy)
        jy[:, 1:] = np.cumsum(ch.length * c, axis=1)
        jz[:, 1:] = np.cumsum(ch.length * s, axis=1)
        li, ls = ch.marker_link, ch.marker_s
        y = jy[:, li] + ls * c[:, li]
        z = jz[:, li] + ls * s[:, li]
        return np.stack([np.zeros_like(y), y, z], axis=-1)
