"""Every candidate effect on the DSNM (solvers.dsnm, through solvers.calibrate.simulate_cycle).

An effect enters the DSNM as one of (SPEC §11, issue 8 item 2):

* a load term registered with ``Model.add_term`` (dsnm ``LoadTerm`` protocol):
  :class:`SparDragTerm` (blade-element drag), :class:`MassDampingTerm`
  (Rayleigh mass term), :class:`CJTorqueTerm` (an extra generalised torque at the
  CCM's compliant joint: cubic stiffness, Coulomb friction, the spring-zero part of
  a contact-angle offset);
* a DSNM parameter or layout change: spar flexibility (3R joints with Es =
  Enominal/flex), contact-angle offset (φsc shifted by q0), base/clamp compliance
  (a compliant joint at the spar root, :func:`clamp_placement`);
* a driver transform (driver lag: φD(t − τ));
* an output transform (camera misalignment, in :mod:`.effects`).

:class:`DSNMSetup` collects what the nominal values and the effects ask for;
:func:`setup_for` builds it and :meth:`DSNMSetup.simulate` runs
:func:`solvers.calibrate.simulate_cycle` with it (the calibration's forward model,
extra physics passed as ``extra_terms`` factories). Units SI; frames: the DSNM's
body frame (x forward, y along the spar at φD = 0, z down).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Callable, Mapping, Sequence

import numpy as np

from geometry.validate import check_positive, check_range

__all__ = ["SparDragTerm", "MassDampingTerm", "CJTorqueTerm", "DSNMSetup", "setup_for", "clamp_placement",
           "ccm_spring_index", "CLAMP_STATION_M", "NOMINAL_TO_DSNM", "DSNM_SIM"]

#: integration settings of every diagnosis run: LSODA with the compiled kernel is cheap enough
#: (~0.1 s CPU per steady cycle on the rigid benchtop) to integrate tightly, so finite-difference
#: sensitivities of 1e-3 relative steps are not drowned by step-size noise (rtol 1e-4 gives
#: ~0.06 mm jumps between neighbouring parameter values, as large as a Jacobian step's effect).
#: The steady-state tolerance sits at the integrator's own floor: at rtol 1e-6 consecutive cycles
#: of a steady run still differ by 0.05–2 µm (2 µm with the stiff clamp joint), so a tolerance of
#: 1 µm was met only by chance and such runs went on to ``max_cycles``.
DSNM_SIM = {"method": "LSODA", "rtol": 1e-6, "atol": 1e-8, "min_cycles": 4, "steady_tol_m": 3e-6,
            "samples_per_cycle": 200, "max_cycles": 40}

#: a warm-started run (:meth:`DSNMSetup.simulate` ``initial_state``) starts within ~0.1 mm of its
#: steady cycle; a 3R spar transient then still needs 4 cycles to fall to ~1 µm at the markers (the
#: cycle-to-cycle test on link centres alone stops too early); it stops after at most 6
WARM_CYCLES = (4, 6)

#: our nominal names (effects.NOMINAL_SPECS, SPAR_SPECS) → the DSNM's parameter: of the CCM
#: (placement 0), or of the spar
NOMINAL_TO_DSNM = {"ks_nm_per_rad": "cj0.ks", "ka_rel": "cj0.ka", "phi_sc_rad": "cj0.phi_sc",
                   "beta_c_s": "cj0.beta_c", "spar_es_rel": "Es_rel", "spar_beta_s": "beta_s"}

#: station of the clamp's compliant joint (m from the wing root); inboard of every compared marker.
#: Not closer: the driven root piece inboard of it would be a 0.06 g link (at 4 mm) whose tiny
#: inertia makes every run 4× dearer for nothing the markers can see.
CLAMP_STATION_M = 0.010


class _Factory:
    """An ``extra_terms`` factory for simulate_cycle: ``f(model, params) -> term``."""

    factory = True

    def __init__(self, fn: Callable):
        self.fn = fn

    def __call__(self, model, params):
        return self.fn(model)


def ccm_spring_index(model) -> int:
    """Index in ``model.springs`` of the CCM's compliant joint (layout placement 0)."""
    lay = model.layout
    if not lay.placements:
        raise ValueError("the layout has no CCM (placements is empty); this effect acts at the CCM's joint")
    pl = lay.placements[0]
    st = pl.center_frac * lay.reach_m(pl.spar) if hasattr(lay, "reach_m") else pl.center_frac * lay.les_reach_m
    best, bd = None, math.inf
    for k, s in enumerate(model.springs):
        if s.kind == "cj" and s.spar == pl.spar and abs(s.station_m - st) < bd:
            best, bd = k, abs(s.station_m - st)
    if best is None:
        raise ValueError("the model has no compliant joint for the CCM")
    return best


@dataclass
class SparDragTerm:
    """Aerodynamic drag on spar segments for a DSNM :class:`~solvers.dsnm.Model` (SI units).

    dF = −½ ρ Cd d |vn| vn ds, vn the velocity component normal to the spar axis (link local y),
    stations on the spar rod only (CCM blocks excluded), forces summed to each link's centre of
    mass with their moments. cd: drag coefficient (normal flow); air_density_kg_m3;
    stations_per_link: blade elements per link (midpoint rule). Build with :meth:`for_model`.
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

    def kernel_terms(self):
        """The same law for the compiled kernel (:class:`solvers.dsnm.KernelTerms`)."""
        from solvers.dsnm import KernelTerms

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


@dataclass
class MassDampingTerm:
    """Rayleigh mass-proportional damping on absolute velocities: F = −α m v, T = −α I ω
    (I the link's inertia tensor in inertial axes, ω inertial), i.e. the generalised force −α M u̇
    on every link (α in 1/s)."""

    alpha_1_s: float
    mass_kg: np.ndarray      # (nb,)
    inertia_kg_m2: np.ndarray  # (nb, 3) principal, link axes

    @classmethod
    def for_model(cls, model, alpha_1_s: float) -> "MassDampingTerm":
        check_range("mass_damping_1_s", alpha_1_s, 0.0, 200.0, "1/s")
        return cls(float(alpha_1_s), np.asarray(model.mass, float), np.asarray(model.inertia, float))

    def kernel_terms(self):
        """The same law for the compiled kernel (:class:`solvers.dsnm.KernelTerms`)."""
        from solvers.dsnm import KernelTerms

        return replace(KernelTerms.empty(), mass_damping=np.array([self.alpha_1_s]))

    def __call__(self, t, r, A, v, w, q, qd):
        """The reference (numpy) evaluation; the DSNM uses :meth:`kernel_terms`."""
        if self.alpha_1_s == 0.0:
            return None
        F = -self.alpha_1_s * self.mass_kg[:, None] * v
        wl = np.einsum("nji,nj->ni", A, w)            # body-axis ω
        T = -self.alpha_1_s * np.einsum("nij,nj->ni", A, self.inertia_kg_m2 * wl)
        return F, T


@dataclass
class CJTorqueTerm:
    """An extra generalised torque at one compliant joint's bending angle q (eq. 3.26's φ row):

        Tq = c0 + c1·q + c3·q³ + Tf·tanh(q̇ / v0)   [N·m; q rad, q̇ rad/s]

    with the kernel's sign convention: Tq acts like the spring's ``ks·q`` (positive Tq restores a
    positive q). Applied as the kernel applies its spring torques: τ = B(−Qᵀ[Tq, 0, 0]) on the
    outer link and −τ on the inner one. The DSNM evaluates it compiled (:meth:`kernel_terms`);
    calling it is the numpy reference.
    """

    spring: int
    inner: int
    outer: int
    R0: np.ndarray
    c0: float = 0.0
    c1: float = 0.0
    c3: float = 0.0
    tf: float = 0.0
    v0: float = 0.2

    def __post_init__(self) -> None:
        for nm in ("c0", "c1", "c3", "tf"):
            if not math.isfinite(getattr(self, nm)):
                raise ValueError(f"CJTorqueTerm {nm} = {getattr(self, nm)!r} must be finite")
        check_positive("v0", self.v0, "rad/s")

    @classmethod
    def at_ccm(cls, model, **coef: float) -> "CJTorqueTerm":
        """The term at the CCM's joint (layout placement 0); ``coef``: c0, c1, c3, tf, v0."""
        s = ccm_spring_index(model)
        sp = model.springs[s]
        return cls(s, int(sp.inner), int(sp.outer), np.asarray(model.sR0[s], float), **coef)

    def law(self, q: float, qd: float) -> float:
        return self.c0 + self.c1 * q + self.c3 * q ** 3 + self.tf * math.tanh(qd / self.v0)

    def kernel_terms(self):
        """The same law for the compiled kernel (:class:`solvers.dsnm.KernelTerms`)."""
        from solvers.dsnm import KernelTerms

        return replace(KernelTerms.empty(), spring_index=np.array([self.spring], dtype=np.int64),
                       spring_data=np.array([[self.c0, self.c1, self.c3, self.tf, self.v0]]))

    def __call__(self, t, r, A, v, w, q, qd):
        from solvers.dsnm.kernel import joint_angles_jac

        tq = float(self.law(float(q[self.spring, 0]), float(qd[self.spring, 0])))
        if tq == 0.0:
            return None
        Ai = A[self.inner] if self.inner >= 0 else np.eye(3)
        B = Ai @ self.R0
        R = B.T @ A[self.outer]
        _q, Q = joint_angles_jac(np.ascontiguousarray(R))
        tau = B @ (-tq * Q[0, :])
        T = np.zeros((A.shape[0], 3))
        T[self.outer] += tau
        if self.inner >= 0:
            T[self.inner] -= tau
        return None, T


def clamp_placement(layout, compliance_rad_per_nm: float, beta_s: float):
    """A compliant joint for the clamp: bending stiffness 1/c at :data:`CLAMP_STATION_M`, twist and
    sweep 10× stiffer (as for a planar spine), no contact, damping βs (the spar's), no mass; a "root"
    placement, so with 3R joints the flexible spar starts after it (no 3R chain in the clamp)."""
    from geometry.joint import CompliantJoint, ks_matrix
    from geometry.wing import CJPlacement

    c = check_range("clamp_compliance_rad_per_nm", compliance_rad_per_nm, 1e-5, 1.0, "rad/(N·m)")
    k = 1.0 / c
    cj = CompliantJoint(ks_matrix(k, 10 * k, 10 * k), np.zeros((3, 3)), -1.0, float(beta_s), 0.0, 0.002, None,
                        "clamp")
    return CJPlacement("les", CLAMP_STATION_M / layout.les_reach_m, cj, kind="root")


@dataclass
class DSNMSetup:
    """What one DSNM run needs: layout, DSNM params (PARAMETER_NAMES, 'cj0.' = the CCM), spar_flex,
    extra load-term factories (``f(model) -> term``), the driver (FourierSeries, rad) and
    output transforms ``(markers (K, M, 3), values) -> markers``."""

    layout: object
    params: dict
    spar_flex: bool
    driver: object
    terms: list = field(default_factory=list)
    outputs: list = field(default_factory=list)
    beta_s: float = 0.0014
    final_state: np.ndarray | None = field(default=None, repr=False)   # set by simulate()
    info: dict = field(default_factory=dict, repr=False)               # set by simulate()

    def add_term(self, fn: Callable) -> None:
        self.terms.append(_Factory(fn))

    def structure(self) -> tuple:
        """What fixes the DSNM's state layout (links): spar flexibility and the extra placements.
        Runs with the same structure can warm-start from each other (:meth:`simulate`)."""
        return (self.spar_flex, len(self.layout.placements))

    def simulate(self, tau: np.ndarray, labels: Sequence[str], *, initial_state: np.ndarray | None = None,
                 **sim_kw) -> np.ndarray:
        """Markers (len(tau), M, 3) [m] of the steady cycle relative to the wing root 'WR' at τ.

        initial_state: warm start (the ``final_state`` of a run with the same :meth:`structure`);
        the steady-state rule then needs only 2 cycles instead of ``min_cycles``. After the run
        ``self.final_state`` holds the end state and ``self.info`` the run's info."""
        from solvers.calibrate import simulate_cycle

        kw = {**DSNM_SIM, **sim_kw}
        if initial_state is not None:
            kw["initial_state"] = initial_state
            kw["min_cycles"] = min(int(kw.get("min_cycles", WARM_CYCLES[0])), WARM_CYCLES[0])
            kw["max_cycles"] = min(int(kw.get("max_cycles", WARM_CYCLES[1])), WARM_CYCLES[1])
        roots = [n for n, st in self.layout.markers if st == 0.0]
        if not roots:
            raise ValueError("layout markers: one marker must sit at the wing root (station 0 m)")
        root = roots[0]
        labs, pos, info = simulate_cycle(self.layout, self.driver, tau, params=self.params,
                                         spar_flex=self.spar_flex, extra_terms=self.terms,
                                         labels=(root, *labels), **kw)
        self.final_state = info.pop("final_state")
        self.info = info
        return pos[:, 1:] - pos[:, :1]


def setup_for(layout, driver, values: Mapping[str, float], effects: Sequence = (), *,
              beta_s: float = 0.0014, spar_flex: bool = False) -> DSNMSetup:
    """The DSNM setup for nominal ``values`` (our names, :data:`NOMINAL_TO_DSNM`) and ``effects``
    (:class:`~.effects.Effect` objects, applied in order through their ``dsnm`` hooks).
    spar_flex: the baseline has the spar's 3R joints (a solid spar; a CCM benchtop's baseline is rigid)."""
    params = {"beta_s": float(beta_s)}
    for k, d in NOMINAL_TO_DSNM.items():
        if k in values:
            params[d] = float(values[k])
    st = DSNMSetup(layout, params, bool(spar_flex), driver, beta_s=float(params["beta_s"]))
    for e in effects:
        if e.dsnm is not None:
            e.dsnm(st, values)
        if e.output is not None:
            st.outputs.append(e.output)
    return st


# ----------------------------------------------------------------------------- effect hooks
def _hook_spar_flex(st: DSNMSetup, v: Mapping[str, float]) -> None:
    f = float(v.get("spar_flex", 0.0))
    if f <= 0:
        return
    st.spar_flex = True
    st.params["Es"] = st.layout.les.modulus_pa / f


def _hook_drag(st: DSNMSetup, v: Mapping[str, float]) -> None:
    cd = float(v.get("drag_cd", 0.0))
    if cd > 0:
        st.add_term(lambda model: SparDragTerm.for_model(model, cd))


def _hook_mass_damping(st: DSNMSetup, v: Mapping[str, float]) -> None:
    a = float(v.get("mass_damping_1_s", 0.0))
    if a > 0:
        st.add_term(lambda model: MassDampingTerm.for_model(model, a))


def _ks_of(model) -> float:
    return float(model.sK[ccm_spring_index(model), 0, 0])


def _hook_cubic(st: DSNMSetup, v: Mapping[str, float]) -> None:
    kap = float(v.get("stiffness_cubic_1_rad2", 0.0))
    if kap != 0:
        st.add_term(lambda model: CJTorqueTerm.at_ccm(model, c3=_ks_of(model) * kap))


def _hook_offset(st: DSNMSetup, v: Mapping[str, float]) -> None:
    q0 = float(v.get("neutral_offset_rad", 0.0))
    if q0 == 0:
        return
    psc = float(st.params.get("cj0.phi_sc", st.layout.placements[0].cj.phi_sc_rad))
    new = psc + q0
    if new == 0 or math.copysign(1.0, new) != math.copysign(1.0, psc):
        new = math.copysign(1e-3, psc)
    st.params["cj0.phi_sc"] = new           # the gap closes at q0 + φsc

    st.add_term(lambda model: CJTorqueTerm.at_ccm(model, c0=-_ks_of(model) * q0))   # ks(q − q0) = ks q − ks q0


def _hook_friction(st: DSNMSetup, v: Mapping[str, float]) -> None:
    tf = float(v.get("friction_nm", 0.0))
    if tf > 0:
        st.add_term(lambda model: CJTorqueTerm.at_ccm(model, tf=tf, v0=0.2))


def _hook_clamp(st: DSNMSetup, v: Mapping[str, float]) -> None:
    c = float(v.get("clamp_compliance_rad_per_nm", 0.0))
    if c > 0:
        st.layout = replace(st.layout, placements=tuple(st.layout.placements) +
                            (clamp_placement(st.layout, c, st.beta_s),))


def _hook_driver_lag(st: DSNMSetup, v: Mapping[str, float]) -> None:
    lag = float(v.get("driver_lag_s", 0.0))
    if lag != 0:
        st.driver = replace(st.driver, t0_s=st.driver.t0_s + lag)   # φD(t − τ)


HOOKS = {"spar_flexibility": _hook_spar_flex, "aero_drag": _hook_drag, "mass_damping": _hook_mass_damping,
         "stiffness_nonlinearity": _hook_cubic, "contact_angle_offset": _hook_offset,
         "joint_friction": _hook_friction, "clamp_compliance": _hook_clamp, "driver_lag": _hook_driver_lag}
