"""Synthetic tethered free-flight recordings with an analytic truth (issue 19).

A generator that the analysis code (``solvers.kinematics.flight``) never imports. The body motion,
the flapping of both wings and their bending/sweep are closed-form functions of time, so every truth
quantity is computed here from its definition (SPEC §7; dissertation eq. 5.11–5.12, 5.20–5.21,
5.25–5.26, D.9–D.16) on the exact motion — velocities by complex-step differentiation of the analytic
positions (exact to round-off), cycle starts by root-finding on the analytic driver angle.

Frames (SPEC §1, dissertation §5.6.2): inertial I with x along the tether, z down, the tether
``TETHER_M`` above the origin; body O at the reference CM (x nose, y right wing, z underside);
``R_OI = Rφ Rθ Rψ``.

Motion: a tethered phase (CM low: the head pulls the tether taut), then free-flight windows
(the CM rises ~14 cm), repeated; forward flight at ~6 m/s; pitch 18° ± 3° with the flapping,
small roll and yaw; surge and heave at the flapping frequency. Wings: leading-edge spars hinged at
the shoulder markers (trailing-edge markers R/LT240, R/LT470 a chord behind, the chord pitched by ζ(t)),
driver φ_D = −A sin Φ + a2 sin 2Φ (positive = wing down; mid upstroke A at
Φ = 2πk), bending b(t)(d/L)² and sweep L w(t)(d/L)² along the spar. The ``fscm474a`` configuration
adds forward tip sweep of ~2 % of R peaking at mid downstroke (the design intent of §5.5–5.7).
Noise N(0, 0.9 mm) per axis, burst dropouts; optionally a marker removed for a whole interval.

Run ``python benchmarks/flight/synth.py OUTDIR`` to write the example session files.
"""
from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

RATE_HZ = 400.0
TETHER_M = 1.0
HALF_SPAN_M = 0.518
SPAR_M = 0.5
BODY = {"HEAD": (0.08, 0.0, -0.05), "NOSE": (0.20, 0.0, -0.03),
        "LSH": (0.10, -0.04, -0.03), "RSH": (0.10, 0.04, -0.03)}
SPAR_D = (0.06, 0.12, 0.18, 0.24, 0.30, 0.36, 0.42, 0.47)
TRAIL_D = (0.24, 0.47)             # trailing-edge (membrane) markers behind these spar stations
CHORD_M = 0.15
DRIVER_D = 0.12                      # the second spar marker (§5.6.3: shoulder + second LE marker)
WINDOWS = ((0.45, 1.55), (2.05, 3.15))   # CM-rise intervals [s] (free flight inside, up to transitions)
DURATION_S = 3.6
NOISE_M = 0.9e-3

CONFIGS = {
    "solid": {"f0": 5.8, "theta0": math.radians(17.0), "sweep_fwd": 0.0},
    "fscm474a": {"f0": 5.7, "theta0": math.radians(18.5), "sweep_fwd": 0.025},
}


def wing_labels() -> list[str]:
    """Leading-edge spar markers R/L + S<mm>."""
    return [f"{s}S{int(round(d * 1000)):03d}" for s in "RL" for d in SPAR_D]


def trail_labels() -> list[str]:
    """Trailing-edge markers R/L + T<mm>, CHORD_M behind the spar marker of the same station."""
    return [f"{s}T{int(round(d * 1000)):03d}" for s in "RL" for d in TRAIL_D]


class Truth:
    """The prescribed motion of one configuration (all methods accept real or complex t)."""

    def __init__(self, config: str = "solid"):
        if config not in CONFIGS:
            raise ValueError(f"config = {config!r}; expected one of {sorted(CONFIGS)}")
        self.config = config
        self.c = CONFIGS[config]

    # -- phase, driver, wing shape ----------------------------------------------------------
    def phase(self, t):
        return 2 * np.pi * self.c["f0"] * t + 0.15 * np.sin(2 * np.pi * t / 1.3)

    def driver(self, t):
        P = self.phase(t)
        return -0.59 * np.sin(P) + 0.05 * np.sin(2 * P)

    def bend(self, t):
        return 0.10 * np.sin(self.phase(t) + 0.8)

    def section_pitch(self, t):
        """Nose-up pitch ζ of the chord line (leading → trailing marker) in body axes [rad]."""
        return 0.12 + 0.10 * np.sin(self.phase(t) + 0.4)

    def sweep(self, t):
        P = self.phase(t)
        return 0.01 * np.sin(P + 1.0) + self.c["sweep_fwd"] * (1 - np.cos(P)) / 2

    # -- body ---------------------------------------------------------------------------------
    def attitude(self, t):
        P = self.phase(t)
        phi = 0.03 * np.sin(2 * np.pi * 0.7 * t) + 0.02 * np.sin(P + 0.3)
        theta = self.c["theta0"] + 0.05 * np.sin(P - 1.0)
        psi = 0.04 * np.sin(2 * np.pi * 0.3 * t + 0.2)
        return phi, theta, psi

    def rise(self, t):
        s = 0.0 * t
        for a, b in WINDOWS:
            s = s + 0.5 * (np.tanh((t - a) / 0.05) - np.tanh((t - b) / 0.05))
        return s

    def cm(self, t):
        P = self.phase(t)
        x = -10.0 + 6.0 * t + 0.004 * np.sin(P + 0.5)
        y = 0.02 * np.sin(2 * np.pi * 0.4 * t)
        z = 0.12 - 0.14 * self.rise(t) + 0.006 * np.sin(P + 2.0)
        return np.stack([x, y, z], -1)

    def R_OI(self, t):
        """eq. 5.11 written out: R_OI = Rφ Rθ Rψ, (..., 3, 3)."""
        phi, th, ps = self.attitude(t)
        cf, sf, ct, st, cp, sp = np.cos(phi), np.sin(phi), np.cos(th), np.sin(th), np.cos(ps), np.sin(ps)
        return np.stack([
            np.stack([ct * cp, ct * sp, -st], -1),
            np.stack([sf * st * cp - cf * sp, sf * st * sp + cf * cp, sf * ct], -1),
            np.stack([cf * st * cp + sf * sp, cf * st * sp - sf * cp, cf * ct], -1)], -2)

    # -- markers --------------------------------------------------------------------------------
    def wing_body(self, label: str, t):
        """Body-frame position relative to the CM [m] of wing marker ``label`` (R/L + S<mm>)."""
        side = 1.0 if label[0] == "R" else -1.0
        d = int(label[2:]) * 1e-3
        s = d / SPAR_M
        beta = self.driver(t) + self.bend(t) * s**2
        h = np.asarray(BODY["RSH" if side > 0 else "LSH"])
        return np.stack([h[0] + SPAR_M * self.sweep(t) * s**2 + 0 * t,
                         h[1] + side * d * np.cos(beta), h[2] + d * np.sin(beta)], -1)

    def trail_body(self, label: str, t):
        """Body-frame position of trailing marker ``label`` (R/L + T<mm>): the lead + chord at pitch ζ."""
        lead = self.wing_body(label[0] + "S" + label[2:], t)
        z = self.section_pitch(t)
        return lead + CHORD_M * np.stack([-np.cos(z), 0 * z, np.sin(z)], -1)

    def inertial(self, label: str, t):
        if label in BODY:
            rO = np.broadcast_to(np.asarray(BODY[label], float), np.shape(t) + (3,))
        elif label[1] == "T":
            rO = self.trail_body(label, t)
        else:
            rO = self.wing_body(label, t)
        return self.cm(t) + np.einsum("...ji,...j->...i", self.R_OI(t), rO)

    # -- truth quantities -------------------------------------------------------------------------
    @staticmethod
    def dt_complex(f, t, h=1e-20):
        """Exact derivative of an analytic f at real t by the complex step."""
        return np.imag(f(np.asarray(t, float) + 1j * h)) / h

    def mid_upstrokes(self, t0: float, t1: float) -> np.ndarray:
        """Times where the shoulder→second-marker line (body frame) crosses 0 going up (phase A)."""
        s1 = (DRIVER_D / SPAR_M) ** 2
        g = lambda t: float(self.driver(t) + self.bend(t) * s1)  # noqa: E731
        ts = np.arange(t0, t1, 1e-3)
        v = np.array([g(x) for x in ts])
        out = [brentq(g, ts[i], ts[i + 1], xtol=1e-13) for i in np.flatnonzero((v[:-1] >= 0) & (v[1:] < 0))]
        return np.array(out)

    def driver_rate(self, t):
        s1 = (DRIVER_D / SPAR_M) ** 2
        return self.dt_complex(lambda x: self.driver(x) + self.bend(x) * s1, t)

    def free_windows(self, t: np.ndarray) -> np.ndarray:
        """eq. 5.12 (z down, tether TETHER_M above the origin) on the exact head: per-sample bool."""
        h = self.inertial("HEAD", t)
        return np.sqrt(h[:, 1] ** 2 + (TETHER_M + h[:, 2]) ** 2) < TETHER_M

    def per_sample(self, t: np.ndarray, omega_mean: float) -> dict:
        """Exact per-sample truth: attitude, CM, J_x, J_z (eq. 5.20–5.21 with Ω = omega_mean) and
        C3 + C4 per spar marker (eq. 5.25–5.26, D.11–D.16; γ = |ζ| where a trailing marker is, else 0;
        ω_dr = |dφ_Dr/dt|)."""
        t = np.asarray(t, float)
        phi, th, ps = self.attitude(t)
        R = self.R_OI(t)
        vcm = np.stack([self.dt_complex(lambda x: self.cm(x)[..., k], t) for k in range(3)], -1)
        vO = np.einsum("nij,nj->ni", R, vcm)
        jx, jz = vO[:, 0] / (HALF_SPAN_M * omega_mean), vO[:, 2] / (HALF_SPAN_M * omega_mean)
        wdr = np.abs(self.driver_rate(t))
        c34 = {}
        for lab in wing_labels():
            rO = self.wing_body(lab, t)
            vI = np.stack([self.dt_complex(lambda x: self.inertial(lab, x)[..., k], t) for k in range(3)], -1)
            vw = np.einsum("nij,nj->ni", R, vI)
            alpha = np.arctan(vw[:, 2] / vw[:, 0])
            V2 = np.sum(vw**2, 1)
            r = (abs(BODY["RSH"][1]) + int(lab[2:]) * 1e-3) / HALF_SPAN_M
            flap = r * HALF_SPAN_M * wdr
            u = vO[:, 0]
            cphi = np.clip((u**2 + flap**2 - V2) / (2 * u * flap), -1, 1)
            inc = np.arccos(cphi)
            x, z = rO[:, 0], rO[:, 2]
            g = np.abs(self.section_pitch(t)) if lab[2:] in {f"{int(round(d * 1000)):03d}" for d in TRAIL_D} \
                else 0.0 * t                                      # D.14: |atan(Δz/Δx)| of the chord = |ζ|
            c3 = (x * np.cos(g) + z * np.sin(g)) * (r / jx) * (2 * alpha * np.sin(inc) + 1)
            c4 = (-z * np.cos(g) + x * np.sin(g)) * alpha * (1 - (r / jx) * np.cos(inc))
            c34[lab] = c3 + c4
        return {"roll": phi, "pitch": th, "yaw": ps, "cm": self.cm(t), "jx": jx, "jz": jz, "c34": c34}


def make(config: str = "solid", seed: int = 0, noise_m: float = NOISE_M, dropout_rate: float = 0.01,
         remove: dict | None = None, duration_s: float = DURATION_S, tethered_only: bool = False):
    """Synthetic recording: (times_s, labels, positions_m (n, m, 3) with NaN dropouts, Truth).

    ``remove`` = {label: (t0, t1)} blanks a marker over an interval; ``tethered_only`` keeps the CM
    low (no free-flight window)."""
    tr = Truth(config)
    if tethered_only:
        tr.rise = lambda t: 0.0 * t          # type: ignore[method-assign]
    rng = np.random.default_rng(seed)
    t = np.arange(int(round(duration_s * RATE_HZ))) / RATE_HZ
    labels = list(BODY) + wing_labels() + trail_labels()
    P = np.stack([tr.inertial(lab, t) for lab in labels], 1)
    P = P + noise_m * rng.standard_normal(P.shape)
    n = len(t)
    for j in range(len(labels)):                 # burst dropouts: 1–6 frames each
        k = 0
        while True:
            k += int(rng.geometric(dropout_rate)) if dropout_rate > 0 else n
            if k >= n:
                break
            L = int(rng.integers(1, 7))
            P[k:k + L, j] = np.nan
            k += L
    for lab, (a, b) in (remove or {}).items():
        P[(t >= a) & (t <= b), labels.index(lab)] = np.nan
    return t, labels, P, tr


def rig_dict(name: str = "free flight, synthetic") -> dict:
    """The ``rig/1`` free-flight description of the synthetic ornithopter (SPEC §10)."""
    return {"schema": "rig/1", "kind": "free_flight", "name": name,
            "spar": {"length_m": SPAR_M, "diameter_m": 0.004, "modulus_pa": 1.34e11, "density_kg_m3": 1600.0},
            "ccm": None,
            "markers": {lab: int(lab[2:]) * 1e-3 for lab in wing_labels() + trail_labels()},
            "body_markers": {k: list(v) for k, v in BODY.items()},
            "gravity": [0.0, 0.0, 9.81], "sample_rate_hz": RATE_HZ,
            "tether_length_m": TETHER_M, "half_span_m": HALF_SPAN_M}


def write_session(outdir: str | Path, seed: int = 0) -> list[Path]:
    """Write freeflight-rig.json and one C3D per configuration into ``outdir``."""
    sys.path.insert(0, str(Path(__file__).resolve().parents[2]))
    from solvers.kinematics import Recording, write_c3d
    out = Path(outdir)
    out.mkdir(parents=True, exist_ok=True)
    paths = [out / "freeflight-rig.json"]
    paths[0].write_text(json.dumps(rig_dict(), indent=2) + "\n")
    for i, cfg in enumerate(CONFIGS):
        t, labels, P, _ = make(cfg, seed=seed + i)
        p = out / f"freeflight-{cfg}.c3d"
        write_c3d(Recording(t, tuple(labels), P, source=p.name), p)
        paths.append(p)
    return paths


if __name__ == "__main__":
    for p in write_session(sys.argv[1] if len(sys.argv) > 1 else "sessions"):
        print(p, p.stat().st_size, "bytes")
