"""DSNM output: a :class:`Trajectory` (time, phases A–D, link poses, joint angles, markers, objectives).

Everything SI (s, m, rad). Link poses are inertial (= clamped body frame: x
forward, y right, z down). Objectives follow eq. 4.5 over the last simulated
cycle (the steady one): tip link relative to root link.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

__all__ = ["Trajectory", "rotation_matrices", "relative_angles"]

_ARRAYS = ("t_s", "r_m", "p", "v_m_s", "wl_rad_s", "link_mass_kg", "link_inertia_kg_m2", "q_rad", "qd_rad_s", "driver_rad", "phase_times_s", "link_spar", "link_s0_m",
           "link_s1_m", "link_cm_station_m", "eps_ss_m", "constraint_error", "velocity_error")
_SCALARS = ("frequency_hz", "half_span_m", "root_link", "tip_link", "cycles_run", "steady", "seconds", "dof",
            "n_links", "max_constraint_error", "max_velocity_error")
_LISTS = ("link_names", "spring_names", "spring_kinds", "marker_labels")


def rotation_matrices(p: np.ndarray) -> np.ndarray:
    """Rotation matrices (…×3×3, local → inertial) from Euler parameters (…×4)."""
    p = p / np.linalg.norm(p, axis=-1, keepdims=True)
    e0, e1, e2, e3 = np.moveaxis(p, -1, 0)
    A = np.empty(p.shape[:-1] + (3, 3))
    A[..., 0, 0] = e0 * e0 + e1 * e1 - e2 * e2 - e3 * e3
    A[..., 0, 1] = 2 * (e1 * e2 - e0 * e3)
    A[..., 0, 2] = 2 * (e1 * e3 + e0 * e2)
    A[..., 1, 0] = 2 * (e1 * e2 + e0 * e3)
    A[..., 1, 1] = e0 * e0 - e1 * e1 + e2 * e2 - e3 * e3
    A[..., 1, 2] = 2 * (e2 * e3 - e0 * e1)
    A[..., 2, 0] = 2 * (e1 * e3 - e0 * e2)
    A[..., 2, 1] = 2 * (e2 * e3 + e0 * e1)
    A[..., 2, 2] = e0 * e0 - e1 * e1 - e2 * e2 + e3 * e3
    return A


def relative_angles(A_inner: np.ndarray, A_outer: np.ndarray) -> np.ndarray:
    """Eq. 3.25 angles (φ, θ, ψ) (rad) of the outer frame seen in the inner frame (…×3)."""
    R = np.swapaxes(A_inner, -1, -2) @ A_outer
    f, g = R[..., :, 0], R[..., :, 1]
    return np.stack([np.arctan2(g[..., 2], g[..., 1]), np.arctan2(-f[..., 2], f[..., 0]),
                     np.arctan2(-g[..., 0], g[..., 1])], axis=-1)


@dataclass(frozen=True)
class Trajectory:
    """Result of :func:`solvers.dsnm.simulate`.

    t_s (nt,) fixed-step output times (s), a cycle starting at phase A at t = 0;
    r_m (nt, nb, 3) link CM positions; p (nt, nb, 4) Euler parameters; v_m_s (nt, nb, 3)
    CM velocities; wl_rad_s (nt, nb, 3) body-frame angular velocities ω′; link_mass_kg (nb,),
    link_inertia_kg_m2 (nb, 3) principal inertia in link axes;
    q_rad, qd_rad_s (nt, ns, 3) joint angles (eq. 3.25) and rates of every spring
    joint (``spring_names``; kinds "cj"/"3r"); driver_rad (nt,) φDr;
    phase_times_s (ncycles, 4) times of phases A, B (UDT), C (MDS), D (DUT);
    eps_ss_m (ncycles−1,) steady-state error of eq. 3.31 per cycle; constraint
    and velocity errors (nt,) = max |Φ| and max |Φ̇| (eq. 3.19–3.20).
    """

    t_s: np.ndarray
    r_m: np.ndarray
    p: np.ndarray
    v_m_s: np.ndarray
    wl_rad_s: np.ndarray
    link_mass_kg: np.ndarray
    link_inertia_kg_m2: np.ndarray
    q_rad: np.ndarray
    qd_rad_s: np.ndarray
    driver_rad: np.ndarray
    phase_times_s: np.ndarray
    link_spar: np.ndarray
    link_s0_m: np.ndarray
    link_s1_m: np.ndarray
    link_cm_station_m: np.ndarray
    eps_ss_m: np.ndarray
    constraint_error: np.ndarray
    velocity_error: np.ndarray
    frequency_hz: float
    half_span_m: float
    root_link: int
    tip_link: int
    cycles_run: int
    steady: bool
    seconds: float
    dof: int
    n_links: int
    max_constraint_error: float
    max_velocity_error: float
    link_names: tuple = ()
    spring_names: tuple = ()
    spring_kinds: tuple = ()
    marker_labels: tuple = ()
    marker_stations_m: np.ndarray = field(default_factory=lambda: np.zeros(0))

    # ---- views --------------------------------------------------------------------------
    @property
    def period_s(self) -> float:
        return 1.0 / self.frequency_hz

    @property
    def samples_per_cycle(self) -> int:
        return int(round(self.period_s / (self.t_s[1] - self.t_s[0])))

    def rotations(self) -> np.ndarray:
        """(nt, nb, 3, 3) link rotation matrices."""
        return rotation_matrices(self.p)

    def final_state(self) -> np.ndarray:
        """The state vector (13·nb: r, Euler parameters, v, body ω) at the last sample, for
        ``simulate(..., initial_state=...)`` (a warm start of a nearby model)."""
        return np.concatenate([self.r_m[-1].ravel(), self.p[-1].ravel(), self.v_m_s[-1].ravel(),
                               self.wl_rad_s[-1].ravel()])

    def cycle_slice(self, k: int = -1) -> slice:
        """Samples of cycle k (default: the last), including its end point."""
        n = self.samples_per_cycle
        k = self.cycles_run + k if k < 0 else k
        return slice(k * n, (k + 1) * n + 1)

    def markers(self, stations_m, spar: str = "les") -> np.ndarray:
        """Positions (nt, n, 3) of points on a spar axis at the given stations (m from the spar root)."""
        st = np.atleast_1d(np.asarray(stations_m, dtype=float))
        A = None
        out = np.empty((len(self.t_s), len(st), 3))
        for n, s in enumerate(st):
            cand = [k for k in range(len(self.link_spar)) if self.link_spar[k] == spar
                    and self.link_s0_m[k] - 1e-12 <= s <= self.link_s1_m[k] + 1e-12]
            if not cand:
                raise ValueError(f"station {s:.4g} m is not on the {spar.upper()} of this trajectory")
            k = cand[0] if s < self.link_s1_m[cand[0]] - 1e-12 or len(cand) == 1 else cand[0]
            if A is None:
                A = self.rotations()
            off = s - self.link_cm_station_m[k]
            out[:, n, :] = self.r_m[:, k, :] + off * A[:, k, :, 1]
        return out

    def marker_positions(self) -> dict[str, np.ndarray]:
        """The layout's markers: label → (nt, 3) positions (m)."""
        if not len(self.marker_labels):
            return {}
        pos = self.markers(self.marker_stations_m)
        return {lab: pos[:, i, :] for i, lab in enumerate(self.marker_labels)}

    def tip_relative(self) -> tuple[np.ndarray, np.ndarray]:
        """Tip link relative to root link: angles (nt, 3) rad (eq. 3.25) and x offset (nt,) m.

        x is (r_tip − r_root) along the root link's x axis (forward, = body x for the
        fixed revolute driver); 0 for a straight, undeformed spar.
        """
        A = self.rotations()
        Ar, At = A[:, self.root_link], A[:, self.tip_link]
        ang = relative_angles(Ar, At)
        x = np.einsum("ti,ti->t", self.r_m[:, self.tip_link] - self.r_m[:, self.root_link], Ar[:, :, 0])
        return ang, x

    def objectives(self) -> dict[str, float]:
        """f1–f4 of eq. 4.5 over the last cycle (SPEC §6): degrees and % of the half span.

        phi_tip_deg = mean |φtip−φroot|, theta_tip_deg = mean |θtip−θroot| over the cycle;
        x_tip_us_pct = mean |xtip−xroot| from MDS to the next UDT; x_tip_ds_pct =
        max (xtip−xroot) from UDT to MDS.
        """
        sl = self.cycle_slice(-1)
        t = self.t_s[sl]
        ang, x = self.tip_relative()
        ang, x = ang[sl], x[sl]
        T = t[-1] - t[0]
        f1 = np.trapezoid(np.abs(ang[:, 0]), t) / T
        f2 = np.trapezoid(np.abs(ang[:, 1]), t) / T
        tA, tB, tC, tD = self.phase_times_s[-1]
        # MDS → next UDT wraps around the cycle end (periodic at steady state)
        tt = np.concatenate([t, t[1:] + T])
        xx = np.concatenate([x, x[1:]])
        m3 = (tt >= tC - 1e-12) & (tt <= tB + T + 1e-12)
        f3 = np.trapezoid(np.abs(xx[m3]), tt[m3]) / (tt[m3][-1] - tt[m3][0])
        m4 = (t >= tB - 1e-12) & (t <= tC + 1e-12)
        f4 = float(np.max(x[m4]))
        R = self.half_span_m
        return {"phi_tip_deg": float(math.degrees(f1)), "theta_tip_deg": float(math.degrees(f2)),
                "x_tip_us_pct": float(100 * f3 / R), "x_tip_ds_pct": float(100 * f4 / R)}

    def kinetic_energy(self) -> np.ndarray:
        """Total kinetic energy (nt,) J: Σ ½ m v² + ½ ω′ᵀ J′ ω′."""
        return (0.5 * np.einsum("n,tni->t", self.link_mass_kg, self.v_m_s ** 2)
                + 0.5 * np.einsum("ni,tni->t", self.link_inertia_kg_m2, self.wl_rad_s ** 2))

    def gravity_energy(self, gravity_m_s2=(0.0, 0.0, 9.81)) -> np.ndarray:
        """Gravitational potential (nt,) J: −Σ m g·r (gravity +z in the body frame)."""
        return -np.einsum("n,tni,i->t", self.link_mass_kg, self.r_m, np.asarray(gravity_m_s2, float))

    # ---- files ----------------------------------------------------------------------------
    def save_npz(self, path) -> Path:
        """Write an .npz (no pickled objects; strings stored as unicode arrays), atomically."""
        import io
        from solvers.io import atomic_write_bytes
        d = {k: np.asarray(getattr(self, k)) for k in _ARRAYS}
        d["marker_stations_m"] = np.asarray(self.marker_stations_m, dtype=float)
        for k in _SCALARS:
            d[k] = np.asarray(getattr(self, k))
        for k in _LISTS:
            d[k] = np.asarray(list(getattr(self, k)), dtype=str)
        d["format"] = np.asarray("dsnm-trajectory/1")
        buf = io.BytesIO()
        np.savez_compressed(buf, **d)
        return atomic_write_bytes(path, buf.getvalue())

    @classmethod
    def load_npz(cls, path) -> "Trajectory":
        """Read a file written by :meth:`save_npz` (allow_pickle=False)."""
        with np.load(path, allow_pickle=False) as z:
            if "format" not in z or str(z["format"]) != "dsnm-trajectory/1":
                raise ValueError(f"{path}: not a dsnm-trajectory/1 file")
            kw = {k: z[k] for k in _ARRAYS}
            kw["marker_stations_m"] = z["marker_stations_m"]
            for k in _SCALARS:
                v = z[k].item()
                kw[k] = v
            for k in _LISTS:
                kw[k] = tuple(str(s) for s in z[k])
        for k in ("root_link", "tip_link", "cycles_run", "dof", "n_links"):
            kw[k] = int(kw[k])
        kw["steady"] = bool(kw["steady"])
        return cls(**kw)
