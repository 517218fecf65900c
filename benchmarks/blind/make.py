"""Blind benchtop recordings made with Exudyn (issue 16, deliverable 8).

An independent multibody model of the benchtop of §3.6 (body clamped, the
leading-edge spar flapped by a crank through a driven hub), integrated by
Exudyn's implicit generalized-α solver, laid out as a camera system would
record it (C3D, 400 Hz, 0.9 mm noise, dropouts) with the ``rig/1`` file a user
would write (SPEC §10, nominal values), and a manifest of the truth that only
the scoring script (and the tests) read. Nothing here imports ``solvers`` or
``workbench``: the diagnosis under test never sees this model.

The model (frames of SPEC §1: x forward, y along the spar, z down; SI):

* **Hub**: a rigid body turned about x at the wing root by the crank,
  φD(t) = r(t)·[c0 − A sin θ + A2 sin(2θ + p2)], θ = 2πf t + ε(t) (ε: a smooth
  random speed fluctuation of the motor, ~0.3 % cycle-to-cycle; r: a C² ramp
  over the first two cycles). Marker ``S020`` sits on the hub arm 20 mm out,
  ``WR`` on the clamped body at the pivot. The spar root is clamped to the hub
  (a rigid joint) unless a mount effect says otherwise.
* **Spar**: a Hencky chain — rigid rod segments joined by spherical joints with
  C++ rigid-body spring-dampers, bending EI/h about x and z and torsion GJ/h
  about y, Kelvin–Voigt damping βs·k. Joints sit at segment midpoints (a
  half segment at each clamped end), which converges to Euler–Bernoulli at
  O(1/N²) (static tip deflection −1/(12N²) relative). ~25 mm segments: 20 on a
  solid spar, 6 inboard and 10 outboard of a CCM. Not the 3R PRB of eq. 3.28.
* **CCM** (CSA of Table 3.3, 114.3 mm, 14.2 g, centre at 40 %): two Delrin
  blocks hinged at the CCM centre by a spherical joint with a rigid-body
  spring-damper whose user function carries this generator's own joint law:
  bending torque ks·φ + contact ks·ka·ρ(φsc − φ) with ρ a C¹ ramp (quadratic
  over δ = 0.15°, then linear) — not the unit step of eq. 3.26 — damping
  βc·(tangent stiffness)·φ̇, twist and sweep 8·ks and 12·ks.
* Gravity +z 9.81 m/s².

Each concealed effect is written in a form no candidate of the diagnosis uses
(other exponents, smoothing, one-sidedness, distribution, axes); see
:data:`CASES` and the manifest. Deterministic from ``--seed``.

    python benchmarks/blind/make.py [--only a,b] [--cycles 25] [--seed 16] [--step 5e-4]
"""
from __future__ import annotations

import argparse
import json
import math
import os
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
DATA = HERE / "data"
MANIFEST = HERE / "manifest.json"

DEG = math.pi / 180.0
RHO_AIR = 1.2            # kg/m³
SPAR_L = 0.5             # m, wing root to tip
SPAR_D = 0.004           # m
SPAR_RHO = 1600.0        # kg/m³
E_NOM = 134e9            # Pa, the rig's (maker's) modulus
G_SPAR = 5.0e9           # Pa, carbon shear modulus (torsion)
CCM_CENTRE = 0.40        # fraction of the spar
CCM_LEN = 0.1143         # m
CCM_MASS = 0.0142        # kg
CCM_SIDE = 0.0127        # m (lw, the sleeve)
KS_NOM = 1.7             # N·m/rad (Table 3.3, CSA)
KA_NOM = 3.88
PHISC_FAR_DEG = -14.0    # CSA with a 1 mm gap (§3.6.2): never reached at this amplitude
BETA_C_NOM = 0.0028      # s
BETA_S_NOM = 0.0014      # s
RATE_HZ = 400.0
NOISE_M = 0.9e-3

SOLID_MARKERS = ["S020"] + [f"S{d:03d}" for d in range(75, 501, 25)]
CCM_MARKERS = ["S020", "S040", "S060", "S080", "S100", "S120", "S140",
               "S260", "S280", "S300", "S325", "S350", "S375", "S400", "S425", "S450", "S475", "S490", "S500"]


# ---------------------------------------------------------------------------------------------- the cases
@dataclass
class Case:
    """One recording: ``kind`` solid|ccm; ``truth`` the physical values (overriding the defaults);
    ``rig`` what the user's rig file says (nominal); ``effects`` concealed physics (name → params);
    ``truth_effects`` the manifest entries; ``contact``: the CCM is meant to reach self-contact."""

    name: str
    kind: str
    category: str                     # control | effect | pair
    truth: dict = field(default_factory=dict)
    rig: dict = field(default_factory=dict)
    effects: dict = field(default_factory=dict)
    truth_effects: list = field(default_factory=list)
    contact: bool = False


def _eff(name, in_library, library, place, axis, params, compare=None, note=""):
    """A manifest entry: ``library`` = names (or name fragments) of diagnosis candidates that count as
    naming this effect; ``place``/``axis`` for an effect outside the library; ``compare`` =
    [{"keys": [param-name fragments], "truth": value, "scale": ...}] for the 25 % parameter check."""
    return {"effect": name, "in_library": in_library, "library_names": list(library), "place": place,
            "axis": list(axis), "params": params, "compare": compare or [], "note": note}


# phi_sc of the contact cases: the CCM's most negative angle at this driver is about −6.3° (measured
# without contact), so −3° puts part of the cycle in contact near the stroke transitions
PHISC_CONTACT_DEG = -3.0

CASES: list[Case] = [
    # --- controls: only mis-set nominal parameters, nothing missing -------------------------------
    Case("ctrl-solid-es", "solid", "control", truth={"es_rel": 0.90, "beta_s": 0.0018}),
    Case("ctrl-ccm-ks", "ccm", "control", truth={"ks": KS_NOM * 1.08, "es_rel": 0.95}),
    Case("ctrl-ccm-beta", "ccm", "control", truth={"beta_c": 0.0040, "es_rel": 1.05}),
    Case("ctrl-ccm-contact", "ccm", "control", contact=True,
         truth={"ks": KS_NOM * 0.94, "ka": 4.6, "phisc_deg": PHISC_CONTACT_DEG - 0.5},
         rig={"phisc_deg": PHISC_CONTACT_DEG}),
    # --- effects a library candidate names, written in another form ------------------------------
    Case("drag-ccm", "ccm", "effect", truth={"es_rel": 0.95},
         effects={"drag_power": {"cd": 3.0, "power": 1.6, "v_ref": 3.0, "from_m": CCM_CENTRE * SPAR_L}},
         truth_effects=[_eff("aero_drag", True, ["aero_drag", "drag"], "outboard spar", "z",
                             {"cd_at_v_ref": 3.0, "power": 1.6, "v_ref_m_s": 3.0, "from_m": 0.2},
                             note="F = -½ρ d Cd v_ref^(2-p) |vn|^(p-1) vn on the outboard spar only (p = 1.6)")]),
    Case("drag-solid-flag", "solid", "effect", truth={"es_rel": 0.92},
         effects={"drag_power": {"cd": 25.0, "power": 2.0, "v_ref": 1.0, "from_m": 0.46}},
         truth_effects=[_eff("aero_drag", True, ["aero_drag", "drag"], "spar tip (last 40 mm)", "z",
                             {"cd": 25.0, "from_m": 0.46},
                             note="a tape flag at the tip: quadratic drag on the last 40 mm only")]),
    Case("hardening-onesided", "ccm", "effect",
         effects={"ccm_power_hardening": {"h": 9.0, "power": 2.5}},
         truth_effects=[_eff("stiffness_nonlinearity", True, ["stiffness_nonlinearity", "hardening", "stiffening",
                                                               "one_sided", "onesided"], "ccm", "x",
                             {"h_rad^-1.5": 9.0, "power": 2.5},
                             note="T += ks·h·max(φ,0)^2.5: hardening on the opening side only")]),
    Case("softening", "ccm", "effect",
         effects={"ccm_softening": {"phi_s_deg": 45.0}},
         truth_effects=[_eff("stiffness_nonlinearity", True, ["stiffness_nonlinearity", "softening"], "ccm", "x",
                             {"phi_s_deg": 45.0}, note="elastic torque ks·φ/(1 + |φ|/φs), both sides")]),
    Case("friction-stribeck", "ccm", "effect",
         effects={"ccm_stribeck": {"tc": 0.008, "ts": 0.013, "v_s": 0.4, "eps": 0.05}},
         truth_effects=[_eff("joint_friction", True, ["joint_friction", "friction", "coulomb"], "ccm", "x",
                             {"tc_nm": 0.008, "ts_nm": 0.013, "v_s_rad_s": 0.4},
                             compare=[{"keys": ["friction"], "truth": 0.0095, "note": "≈ mean of Tc..Ts"}],
                             note="(Tc + (Ts−Tc)e^{−(q̇/vs)²})·(2/π)atan(q̇/ε): Stribeck, atan smoothing")]),
    Case("mount-hardening", "ccm", "effect",
         effects={"mount_bending": {"k": 30.0, "theta_h_deg": 1.5, "d": 0.004}},
         truth_effects=[_eff("clamp_compliance", True, ["clamp_compliance", "clamp", "mount"], "mount", "x",
                             {"k_nm_per_rad": 30.0, "theta_h_deg": 1.5, "d_nms": 0.004},
                             compare=[{"keys": ["clamp_compliance"], "truth": 1 / 30.0,
                                       "note": "small-angle compliance 1/k"}],
                             note="at the root (y = 0): T = k θ (1 + (θ/θh)²) + d θ̇, hardening, own damping")]),
    Case("air-damping-linear", "ccm", "effect",
         effects={"viscous_line": {"c": 0.04}},
         truth_effects=[_eff("mass_damping", True, ["mass_damping", "damping", "viscous"], "spar (all links)", "z",
                             {"c_n_s_per_m2": 0.04},
                             note="F = −c·ds·v on spar length only (CCM blocks carry none), not ∝ mass")]),
    Case("camera-rotvec", "ccm", "effect",
         effects={"camera": {"axis": [0.25, 0.55, 0.80], "angle_deg": 1.3, "shift_mm": [3.0, -2.0, 1.5]}},
         truth_effects=[_eff("camera_misalignment", True, ["camera"], "camera frame", "x",
                             {"axis": [0.25, 0.55, 0.80], "angle_deg": 1.3, "shift_mm": [3.0, -2.0, 1.5]},
                             note="one Rodrigues rotation about a skew axis + an origin shift")]),
    Case("contact-hertz", "ccm", "effect", contact=True,
         truth={"phisc_deg": PHISC_CONTACT_DEG}, rig={"phisc_deg": PHISC_CONTACT_DEG},
         effects={"contact_power": {"power": 1.5, "delta_deg": 3.0}},
         truth_effects=[_eff("contact_law", True, ["contact", "phi_sc", "ka"], "ccm", "x",
                             {"power": 1.5, "delta_deg": 3.0},
                             note="contact torque ks·ka·x^1.5/δ^0.5 (Hertz-like) instead of linear")]),
    Case("contact-hunt-crossley", "ccm", "effect", contact=True,
         truth={"phisc_deg": PHISC_CONTACT_DEG}, rig={"phisc_deg": PHISC_CONTACT_DEG},
         effects={"contact_hc": {"lam": 0.6}},
         truth_effects=[_eff("contact_damping", True, ["contact", "damping"], "ccm", "x", {"lambda_s": 0.6},
                             note="Hunt–Crossley: contact torque × (1 + λ·closing rate)")]),
    Case("contact-offset-elastic", "ccm", "effect", contact=True,
         truth={"phisc_deg": PHISC_CONTACT_DEG}, rig={"phisc_deg": PHISC_CONTACT_DEG},
         effects={"ccm_offset": {"q0_deg": 1.2}},
         truth_effects=[_eff("contact_angle_offset", True, ["contact_angle_offset", "offset", "neutral"], "ccm",
                             "x", {"q0_deg": 1.2},
                             compare=[{"keys": ["neutral_offset", "offset"], "truth": 1.2 * DEG}],
                             note="residual bend in the hinge only; the contact onset stays at φsc")]),
    # --- effects no candidate names -------------------------------------------------------------
    Case("spar-defect-solid", "solid", "effect",
         effects={"spar_defect": {"at_m": 0.18, "ei_factor": 0.1}},
         truth_effects=[_eff("spar_stiffness_defect", False, [], "spar at 0.18 m", "x",
                             {"at_m": 0.18, "ei_factor": 0.1, "length_m": 0.025},
                             note="one 25 mm stretch with a tenth of the bending stiffness (both planes)")]),
    Case("tip-mass-solid", "solid", "effect",
         effects={"tip_mass": {"mass": 0.001, "at_m": 0.495}},
         truth_effects=[_eff("tip_mass", False, [], "spar tip", "z", {"mass_kg": 0.001, "at_m": 0.495},
                             note="a 1 g point mass at the tip (marker cluster, glue)")]),
    Case("lift-x-ccm", "ccm", "effect",
         effects={"lift_x": {"cl": 4.0, "from_m": CCM_CENTRE * SPAR_L}},
         truth_effects=[_eff("lift_normal_to_velocity", False, [], "outboard spar", "x",
                             {"cl": 4.0, "from_m": 0.2},
                             note="F = ½ρ CL d |vn| (ê × vn): a lift-like force normal to velocity and spar")]),
    Case("mount-skew-ccm", "ccm", "effect",
         effects={"mount_skew": {"k": 60.0, "tilt_deg": 30.0, "k_stiff": 2000.0, "d": 0.003}},
         truth_effects=[_eff("mount_skew_compliance", False, [], "mount", "xz",
                             {"k_nm_per_rad": 60.0, "axis_tilt_deg_from_x_to_z": 30.0},
                             note="the clamp yields about an axis 30° from x toward z: flap moments sweep the spar")]),
    Case("ccm-skew-hinge", "ccm", "effect",
         effects={"ccm_skew": {"tilt_deg": 12.0, "sweep_rel": 2.0}},
         truth_effects=[_eff("ccm_bending_sweep_coupling", False, [], "ccm", "xz",
                             {"hinge_tilt_deg": 12.0, "sweep_stiffness_rel": 2.0},
                             note="hinge axis tilted 12° toward z, sweep only 2·ks: bending drives sweep")]),
    Case("pivot-bounce-ccm", "ccm", "effect",
         effects={"pivot_z": {"k": 1800.0, "d": 1.0}},
         truth_effects=[_eff("pivot_bearing_compliance", False, [], "mount", "z",
                             {"k_n_per_m": 1800.0, "d_ns_per_m": 1.0},
                             note="the hub's pivot sits in a bearing that gives in z (the hub, S020 with it)")]),
    Case("backlash-mount-ccm", "ccm", "effect",
         effects={"mount_backlash": {"k": 80.0, "b_deg": 0.3, "d": 0.002}},
         truth_effects=[_eff("mount_backlash", False, [], "mount", "x",
                             {"k_nm_per_rad": 80.0, "b_deg": 0.3},
                             note="T = k(θ − b·tanh(θ/b)) + d θ̇: play of ±b in the clamp about x")]),
    # --- pairs ------------------------------------------------------------------------------------
    Case("pair-drag-mount", "ccm", "pair",
         effects={"drag_power": {"cd": 3.0, "power": 1.6, "v_ref": 3.0, "from_m": CCM_CENTRE * SPAR_L},
                  "mount_bending": {"k": 30.0, "theta_h_deg": 1.5, "d": 0.004}},
         truth_effects=[_eff("aero_drag", True, ["aero_drag", "drag"], "outboard spar", "z",
                             {"cd_at_v_ref": 3.0, "power": 1.6}),
                        _eff("clamp_compliance", True, ["clamp_compliance", "clamp", "mount"], "mount", "x",
                             {"k_nm_per_rad": 30.0, "theta_h_deg": 1.5},
                             compare=[{"keys": ["clamp_compliance"], "truth": 1 / 30.0}])]),
    Case("pair-hardening-friction", "ccm", "pair",
         effects={"ccm_power_hardening": {"h": 9.0, "power": 2.5},
                  "ccm_stribeck": {"tc": 0.008, "ts": 0.013, "v_s": 0.4, "eps": 0.05}},
         truth_effects=[_eff("stiffness_nonlinearity", True, ["stiffness_nonlinearity", "hardening", "stiffening",
                                                               "one_sided", "onesided"], "ccm", "x",
                             {"h": 9.0, "power": 2.5}),
                        _eff("joint_friction", True, ["joint_friction", "friction", "coulomb"], "ccm", "x",
                             {"tc_nm": 0.008, "ts_nm": 0.013},
                             compare=[{"keys": ["friction"], "truth": 0.0095}])]),
]


def defaults(case: Case) -> tuple[dict, dict]:
    """(truth, rig nominal) physical values of a case (SI)."""
    rig = {"es_rel": 1.0, "beta_s": BETA_S_NOM, "ks": KS_NOM, "ka": KA_NOM, "phisc_deg": PHISC_FAR_DEG,
           "beta_c": BETA_C_NOM}
    rig.update(case.rig)
    truth = dict(rig)
    truth.update(case.truth)
    return truth, rig


# ---------------------------------------------------------------------------------------------- the driver
@dataclass(frozen=True)
class Driver:
    """φD(t) = r(t)·(c0 − A sin θ + A2 sin(2θ + p2)), θ = ω t + ε(t); ε = Σ a_k sin(ω_k t + b_k)."""

    f_hz: float
    c0: float
    A: float
    A2: float
    p2: float
    eps_amp: tuple
    eps_w: tuple
    eps_ph: tuple
    t_ramp: float

    def theta(self, t):
        e = sum(a * np.sin(w * t + p) for a, w, p in zip(self.eps_amp, self.eps_w, self.eps_ph))
        return 2 * np.pi * self.f_hz * t + e

    def ramp(self, t):
        s = np.clip(t / self.t_ramp, 0.0, 1.0)
        return s ** 3 * (10 - 15 * s + 6 * s * s)          # C² smoothstep

    def __call__(self, t):
        th = self.theta(t)
        return self.ramp(t) * (self.c0 - self.A * np.sin(th) + self.A2 * np.sin(2 * th + self.p2))


def make_driver(rng: np.random.Generator) -> Driver:
    f = rng.uniform(4.1, 4.6)
    # speed fluctuation: three slow components (0.3–1.3 Hz), ~0.3 % rms period jitter
    w = tuple(2 * np.pi * rng.uniform(0.3, 1.3, 3))
    amp = tuple(0.012 * rng.uniform(0.6, 1.0, 3))
    return Driver(f, rng.uniform(-11, -8) * DEG, rng.uniform(26, 30) * DEG, rng.uniform(1.5, 3.0) * DEG,
                  rng.uniform(-0.6, 0.6), amp, w, tuple(rng.uniform(0, 2 * np.pi, 3)), 2.0 / f)


# ---------------------------------------------------------------------------------------------- geometry
@dataclass
class Body:
    """A rigid piece of the chain: material intervals along y (from, to, mass per length or lumped)."""

    y0: float
    y1: float
    parts: list = field(default_factory=list)     # (mass, y_cm, Ixx, Iyy, Izz about own cm)
    markers: list = field(default_factory=list)

    def add_rod(self, a, b, r=SPAR_D / 2, rho=SPAR_RHO):
        m = rho * math.pi * r * r * (b - a)
        Lx = b - a
        self.parts.append((m, 0.5 * (a + b), m * (Lx * Lx / 12 + r * r / 4), m * r * r / 2,
                           m * (Lx * Lx / 12 + r * r / 4)))

    def add_block(self, a, b, m, side=CCM_SIDE):
        Lx = b - a
        self.parts.append((m, 0.5 * (a + b), m * (Lx * Lx + side * side) / 12, m * side * side / 6,
                           m * (Lx * Lx + side * side) / 12))

    def add_point(self, y, m):
        self.parts.append((m, y, 0.0, 0.0, 0.0))

    def inertia(self):
        m = sum(p[0] for p in self.parts)
        yc = sum(p[0] * p[1] for p in self.parts) / m
        Ixx = sum(p[2] + p[0] * (p[1] - yc) ** 2 for p in self.parts)
        Iyy = sum(p[3] for p in self.parts)
        Izz = sum(p[4] + p[0] * (p[1] - yc) ** 2 for p in self.parts)
        return m, yc, np.diag([Ixx, max(Iyy, 1e-12), Izz])


def _chain(a: float, b: float, n: int):
    """Midpoint Hencky joints of a spar piece [a, b] clamped at both ends: n joints, n+1 pieces."""
    h = (b - a) / n
    joints = [a + h / 2 + i * h for i in range(n)]
    return h, joints


def build_layout(case: Case, truth: dict):
    """Bodies (root → tip) and the joints between them [(station, kind, h)]."""
    eff = case.effects
    if case.kind == "solid":
        h, js = _chain(0.0, SPAR_L, 20)
        cuts = [0.0] + js + [SPAR_L]
        bodies = [Body(cuts[i], cuts[i + 1]) for i in range(len(cuts) - 1)]
        for bd in bodies:
            bd.add_rod(bd.y0, bd.y1)
        joints = [(y, "spar", h) for y in js]
    else:
        c = CCM_CENTRE * SPAR_L
        a, b = c - CCM_LEN / 2, c + CCM_LEN / 2
        hi, ji = _chain(0.0, a, 6)
        ho, jo = _chain(b, SPAR_L, 10)
        cuts = [0.0] + ji + [c] + jo + [SPAR_L]
        bodies = [Body(cuts[i], cuts[i + 1]) for i in range(len(cuts) - 1)]
        for bd in bodies:
            if bd.y1 <= a + 1e-12 or bd.y0 >= b - 1e-12:
                bd.add_rod(bd.y0, bd.y1)
            elif bd.y1 <= c + 1e-12:            # inboard spar stub + CCM root half
                bd.add_rod(bd.y0, a)
                bd.add_block(a, c, CCM_MASS / 2)
            else:                                # CCM tip half + outboard spar stub
                bd.add_block(c, b, CCM_MASS / 2)
                bd.add_rod(b, bd.y1)
        joints = [(y, "spar", hi) for y in ji] + [(c, "ccm", None)] + [(y, "spar", ho) for y in jo]
    if "tip_mass" in eff:
        bodies[-1].add_point(eff["tip_mass"]["at_m"], eff["tip_mass"]["mass"])
    return bodies, joints


def marker_labels(case: Case) -> list[str]:
    return ["WR"] + (SOLID_MARKERS if case.kind == "solid" else CCM_MARKERS)


def label_distance(lab: str) -> float:
    return 0.0 if lab == "WR" else int(lab[1:]) * 1e-3


# ---------------------------------------------------------------------------------------------- joint laws
def _ramp(x, d):
    """C¹ ramp: 0 (x ≤ 0), x²/(2d) (0 < x < d), x − d/2 (x ≥ d); and its slope."""
    if x <= 0.0:
        return 0.0, 0.0
    if x < d:
        return x * x / (2 * d), x / d
    return x - d / 2, 1.0


def ccm_law(truth: dict, eff: dict):
    """The CCM connector's user function (torque in the joint-0 frame, resistive, as Exudyn expects)."""
    ks = float(truth["ks"])
    ka = float(truth["ka"])
    phisc = float(truth["phisc_deg"]) * DEG
    beta = float(truth["beta_c"])
    k_tw, k_sw = 8.0 * ks, 12.0 * ks
    delta = 0.15 * DEG
    tilt = eff.get("ccm_skew", {}).get("tilt_deg", 0.0) * DEG
    if "ccm_skew" in eff:
        k_sw = eff["ccm_skew"]["sweep_rel"] * ks
    ct, st = math.cos(tilt), math.sin(tilt)
    hard = eff.get("ccm_power_hardening")
    soft = eff.get("ccm_softening")
    strb = eff.get("ccm_stribeck")
    cpow = eff.get("contact_power")
    hc = eff.get("contact_hc")
    q0 = eff.get("ccm_offset", {}).get("q0_deg", 0.0) * DEG

    def uf(mbs, t, itemNumber, displacement, rotation, velocity, angularVelocity, stiffness, damping, rotJ0,
           rotJ1, offset):
        # hinge frame: x turned by `tilt` toward z about y (0 for the CSA's planar spine)
        rx, ry, rz = rotation[0], rotation[1], rotation[2]
        wx, wy, wz = angularVelocity[0], angularVelocity[1], angularVelocity[2]
        phi = ct * rx + st * rz
        psi = -st * rx + ct * rz
        dphi = ct * wx + st * wz
        dpsi = -st * wx + ct * wz
        el = phi - q0
        if soft is not None:
            tb = ks * el / (1.0 + abs(el) / (soft["phi_s_deg"] * DEG))
            kt = ks / (1.0 + abs(el) / (soft["phi_s_deg"] * DEG)) ** 2
        else:
            tb, kt = ks * el, ks
        if hard is not None and el > 0:
            p = hard["power"]
            tb += ks * hard["h"] * el ** p
            kt += ks * hard["h"] * p * el ** (p - 1)
        x = phisc - phi                        # penetration past contact (> 0 in contact)
        if cpow is not None:
            dH = cpow["delta_deg"] * DEG
            p = cpow["power"]
            r, dr = ((x ** p) / dH ** (p - 1), p * x ** (p - 1) / dH ** (p - 1)) if x > 0 else (0.0, 0.0)
        else:
            r, dr = _ramp(x, delta)
        tc = -ks * ka * r
        if hc is not None:
            tc *= max(0.0, 1.0 - hc["lam"] * dphi)   # closing rate = −φ̇; never pulls
        kt += ks * ka * dr
        tb += tc + beta * kt * dphi
        if strb is not None:
            v = dphi
            tb += (strb["tc"] + (strb["ts"] - strb["tc"]) * math.exp(-(v / strb["v_s"]) ** 2)) * \
                (2 / math.pi) * math.atan(v / strb["eps"])
        tsw = k_sw * psi + beta * k_sw * dpsi
        ttw = k_tw * ry + beta * k_tw * wy
        return [0.0, 0.0, 0.0, ct * tb - st * tsw, ttw, st * tb + ct * tsw]

    return uf


def mount_law(eff: dict):
    """Mount (hub → spar root) connector user function, or None for a rigid clamp."""
    if "mount_bending" in eff:
        p = eff["mount_bending"]
        k, th, d = p["k"], p["theta_h_deg"] * DEG, p["d"]

        def uf(mbs, t, i, disp, rot, vel, w, K, D, r0, r1, off):
            a = rot[0]
            return [0.0, 0.0, 0.0, k * a * (1 + (a / th) ** 2) + d * w[0], 500.0 * rot[1] + 0.01 * w[1],
                    500.0 * rot[2] + 0.01 * w[2]]
        return uf
    if "mount_backlash" in eff:
        p = eff["mount_backlash"]
        k, b, d = p["k"], p["b_deg"] * DEG, p["d"]

        def uf(mbs, t, i, disp, rot, vel, w, K, D, r0, r1, off):
            a = rot[0]
            return [0.0, 0.0, 0.0, k * (a - b * math.tanh(a / b)) + d * w[0], 500.0 * rot[1] + 0.01 * w[1],
                    500.0 * rot[2] + 0.01 * w[2]]
        return uf
    return None


# ---------------------------------------------------------------------------------------------- simulate
@dataclass
class Built:
    """An assembled Exudyn system of a case and the items the runs read back."""

    SC: object
    mbs: object
    labels: list
    sensors: list
    ccm_sensors: tuple | None
    n_bodies: int
    tip_body: object
    tip_local: list


def build(case: Case, truth: dict, drv, gravity: bool = True, tip_force=None) -> Built:
    """The Exudyn model of a case (module docstring). ``tip_force`` [N] (global, constant) at the spar tip
    and ``gravity=False`` are for the physics checks of the tests."""
    import exudyn as exu
    from exudyn.itemInterface import (LoadForceVector, MarkerBodyRigid, MarkerBodyPosition,
                                      ObjectConnectorRigidBodySpringDamper, ObjectConnectorCartesianSpringDamper,
                                      SensorBody, VObjectConnectorRigidBodySpringDamper,
                                      VObjectConnectorCartesianSpringDamper)
    from exudyn.rigidBodyUtilities import RigidBodyInertia

    eff = case.effects
    bodies, joints = build_layout(case, truth)
    grav = [0.0, 0.0, 9.81] if gravity else [0.0, 0.0, 0.0]
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    ground = mbs.CreateGround(referencePosition=[0, 0, 0])
    E = E_NOM * truth["es_rel"]
    I_area = math.pi * SPAR_D ** 4 / 64
    J_area = 2 * I_area
    EI, GJ = E * I_area, G_SPAR * J_area
    beta_s = float(truth["beta_s"])

    # hub: driven about x at the origin; carries the S020 arm
    hub = mbs.CreateRigidBody(referencePosition=[0, 0.01, 0], inertia=RigidBodyInertia(
        mass=0.01, inertiaTensor=np.diag([2e-6, 1e-6, 2e-6])), gravity=grav)

    def offset(mbs_, t, itemNumber, pars):
        return [0, 0, 0, float(drv(t)), 0, 0]

    if "pivot_z" in eff:
        # the pivot gives in z: a light slider on a vertical (global z) prismatic joint carries the hub, which turns
        # on it with the driver; a spring-damper to ground carries it. (Until session 12 the hub's own joint freed z
        # in the joint frame that turns with the driver offset — a slide along the hub's turned z axis, sprung
        # vertically, which no rig has and which moved the hub along y as well; docs/decisions.md, session 12.)
        slider = mbs.CreateRigidBody(referencePosition=[0, 0, 0], inertia=RigidBodyInertia(
            mass=1e-4, inertiaTensor=np.diag([1e-9, 1e-9, 1e-9])), gravity=grav)
        mbs.CreateGenericJoint(bodyNumbers=[ground, slider], position=[0, 0, 0], constrainedAxes=[1, 1, 0, 1, 1, 1],
                               useGlobalFrame=True)
        mbs.CreateGenericJoint(bodyNumbers=[slider, hub], position=[0, 0, 0], constrainedAxes=[1, 1, 1, 1, 1, 1],
                               useGlobalFrame=True, offsetUserFunction=offset)
        mg = mbs.AddMarker(MarkerBodyPosition(bodyNumber=ground, localPosition=[0, 0, 0]))
        mh = mbs.AddMarker(MarkerBodyPosition(bodyNumber=hub, localPosition=[0, -0.01, 0]))
        pz = eff["pivot_z"]
        mbs.AddObject(ObjectConnectorCartesianSpringDamper(
            markerNumbers=[mg, mh], stiffness=[0, 0, pz["k"]], damping=[0, 0, pz["d"]],
            visualization=VObjectConnectorCartesianSpringDamper(show=False)))
    else:
        mbs.CreateGenericJoint(bodyNumbers=[ground, hub], position=[0, 0, 0], constrainedAxes=[1, 1, 1, 1, 1, 1],
                               useGlobalFrame=True, offsetUserFunction=offset)
    ex_bodies = []
    defect = eff.get("spar_defect")
    for bd in bodies:
        m, yc, Ic = bd.inertia()
        b = mbs.CreateRigidBody(referencePosition=[0, yc, 0], inertia=RigidBodyInertia(mass=m, inertiaTensor=Ic),
                                gravity=grav)
        ex_bodies.append((b, yc))

    def rbsd(b0, y0c, b1, y1c, y, K=None, D=None, uf=None, R=None):
        HT = np.eye(4)
        if R is not None:
            HT[:3, :3] = R
        HT[:3, 3] = [0, y - y0c, 0]
        m0 = mbs.AddMarker(MarkerBodyRigid(bodyNumber=b0, localPosition=[0, y - y0c, 0]))
        m1 = mbs.AddMarker(MarkerBodyRigid(bodyNumber=b1, localPosition=[0, y - y1c, 0]))
        kw = {}
        if uf is not None:
            kw["springForceTorqueUserFunction"] = uf
        mbs.AddObject(ObjectConnectorRigidBodySpringDamper(
            markerNumbers=[m0, m1], stiffness=np.zeros((6, 6)) if K is None else K,
            damping=np.zeros((6, 6)) if D is None else D,
            visualization=VObjectConnectorRigidBodySpringDamper(show=False), **kw))

    # mount: hub → spar root body
    b_root, yc_root = ex_bodies[0]
    mlaw = mount_law(eff)
    if mlaw is not None:
        mbs.CreateSphericalJoint(bodyNumbers=[hub, b_root], position=[0, 0, 0], useGlobalFrame=True)
        rbsd(hub, 0.01, b_root, yc_root, 0.0, uf=mlaw)
    elif "mount_skew" in eff:
        p = eff["mount_skew"]
        a = p["tilt_deg"] * DEG
        n = np.array([math.cos(a), 0.0, math.sin(a)])        # soft axis: x tilted toward z
        Krot = p["k"] * np.outer(n, n) + p["k_stiff"] * (np.eye(3) - np.outer(n, n))
        K = np.zeros((6, 6))
        K[3:, 3:] = Krot
        D = np.zeros((6, 6))
        D[3:, 3:] = p["d"] * np.outer(n, n) + 0.01 * (np.eye(3) - np.outer(n, n))
        mbs.CreateSphericalJoint(bodyNumbers=[hub, b_root], position=[0, 0, 0], useGlobalFrame=True)
        rbsd(hub, 0.01, b_root, yc_root, 0.0, K=K, D=D)
    else:
        mbs.CreateGenericJoint(bodyNumbers=[hub, b_root], position=[0, 0, 0], constrainedAxes=[1, 1, 1, 1, 1, 1],
                               useGlobalFrame=True)
    # the chain
    for j, (y, kind, h) in enumerate(joints):
        b0, y0c = ex_bodies[j]
        b1, y1c = ex_bodies[j + 1]
        mbs.CreateSphericalJoint(bodyNumbers=[b0, b1], position=[0, y, 0], useGlobalFrame=True)
        if kind == "spar":
            f = defect["ei_factor"] if defect is not None and abs(y - defect["at_m"]) < h / 2 else 1.0
            kb = f * EI / h
            K = np.zeros((6, 6))
            K[3:, 3:] = np.diag([kb, GJ / h, kb])
            rbsd(b0, y0c, b1, y1c, y, K=K, D=beta_s * K)
        else:
            rbsd(b0, y0c, b1, y1c, y, uf=ccm_law(truth, eff))

    # distributed aerodynamic loads: one Cartesian "spring-damper" to ground per load station whose user
    # function returns the aerodynamic force from the station's absolute position and velocity
    def body_at(y):
        for k, bd in enumerate(bodies):
            if bd.y0 - 1e-12 <= y <= bd.y1 + 1e-12:
                return k
        return len(bodies) - 1

    aero = [k for k in ("drag_power", "lift_x", "viscous_line") if k in eff]
    if aero:
        rods = []                             # load stations on spar material only (CCM blocks carry none)
        st_len = 0.0125
        for k, bd in enumerate(bodies):
            a0, a1 = bd.y0, bd.y1
            if case.kind == "ccm":
                c = CCM_CENTRE * SPAR_L
                lo, hi = c - CCM_LEN / 2, c + CCM_LEN / 2
                if a1 <= c + 1e-12 and a1 > lo:
                    a1 = lo
                elif a0 >= c - 1e-12 and a0 < hi:
                    a0 = hi
            nseg = max(1, int(round((a1 - a0) / st_len)))
            for i in range(nseg):
                ya = a0 + (i + 0.5) * (a1 - a0) / nseg
                rods.append((k, ya, (a1 - a0) / nseg))
        mg = mbs.AddMarker(MarkerBodyPosition(bodyNumber=ground, localPosition=[0, 0, 0]))
        for (k, ya, ds) in rods:
            coef = {}
            if "drag_power" in eff and ya >= eff["drag_power"]["from_m"]:
                p = eff["drag_power"]
                coef["drag"] = (0.5 * RHO_AIR * SPAR_D * p["cd"] * p["v_ref"] ** (2 - p["power"]) * ds, p["power"])
            if "lift_x" in eff and ya >= eff["lift_x"]["from_m"]:
                coef["lift"] = 0.5 * RHO_AIR * SPAR_D * eff["lift_x"]["cl"] * ds
            if "viscous_line" in eff:
                coef["visc"] = eff["viscous_line"]["c"] * ds
            if not coef:
                continue
            b, yc = ex_bodies[k]
            mk = mbs.AddMarker(MarkerBodyPosition(bodyNumber=b, localPosition=[0, ya - yc, 0]))

            def fuf(mbs_, t, itemNumber, u, v, k_, d_, off, coef=coef):
                # ê: unit vector from the pivot to the station (the spar's line); vn ⟂ ê
                r = math.sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]) or 1.0
                e = (u[0] / r, u[1] / r, u[2] / r)
                vp = v[0] * e[0] + v[1] * e[1] + v[2] * e[2]
                vn = (v[0] - vp * e[0], v[1] - vp * e[1], v[2] - vp * e[2])
                s = math.sqrt(vn[0] ** 2 + vn[1] ** 2 + vn[2] ** 2)
                F = [0.0, 0.0, 0.0]
                if "drag" in coef:
                    c, p = coef["drag"]
                    g = c * s ** (p - 1.0)
                    F = [F[i] - g * vn[i] for i in range(3)]
                if "lift" in coef:
                    c = coef["lift"] * s
                    cr = (e[1] * vn[2] - e[2] * vn[1], e[2] * vn[0] - e[0] * vn[2], e[0] * vn[1] - e[1] * vn[0])
                    F = [F[i] + c * cr[i] for i in range(3)]
                if "visc" in coef:
                    F = [F[i] - coef["visc"] * v[i] for i in range(3)]
                return [-F[0], -F[1], -F[2]]          # the connector applies −f on its second marker

            mbs.AddObject(ObjectConnectorCartesianSpringDamper(
                markerNumbers=[mg, mk], stiffness=[0, 0, 0], damping=[0, 0, 0], springForceUserFunction=fuf,
                visualization=VObjectConnectorCartesianSpringDamper(show=False)))

    labels = marker_labels(case)
    sensors = []
    for lab in labels:
        d = label_distance(lab)
        if lab == "WR":
            sensors.append(None)
        elif lab == "S020":
            sensors.append(mbs.AddSensor(SensorBody(bodyNumber=hub, localPosition=[0, 0.02 - 0.01, 0],
                                                    storeInternal=True,
                                                    outputVariableType=exu.OutputVariableType.Position)))
        else:
            k = body_at(d)
            b, yc = ex_bodies[k]
            sensors.append(mbs.AddSensor(SensorBody(bodyNumber=b, localPosition=[0, d - yc, 0], storeInternal=True,
                                                    outputVariableType=exu.OutputVariableType.Position)))
    ccm_sensor = None
    if case.kind == "ccm":
        k = [i for i, (y, kind, h) in enumerate(joints) if kind == "ccm"][0]
        # the CCM angle: orientation of its two halves (for the manifest: contact fraction, range)
        s0 = mbs.AddSensor(SensorBody(bodyNumber=ex_bodies[k][0], storeInternal=True,
                                      outputVariableType=exu.OutputVariableType.Rotation))
        s1 = mbs.AddSensor(SensorBody(bodyNumber=ex_bodies[k + 1][0], storeInternal=True,
                                      outputVariableType=exu.OutputVariableType.Rotation))
        ccm_sensor = (s0, s1)
    tb, tyc = ex_bodies[-1]
    tip_local = [0, SPAR_L - tyc, 0]
    if tip_force is not None:
        mt = mbs.AddMarker(MarkerBodyPosition(bodyNumber=tb, localPosition=tip_local))
        mbs.AddLoad(LoadForceVector(markerNumber=mt, loadVector=list(tip_force)))
    mbs.Assemble()
    return Built(SC, mbs, labels, sensors, ccm_sensor, len(bodies) + 1, tb, tip_local)


def _settings(exu, t_end: float, step: float, out_dt: float | None):
    ss = exu.SimulationSettings()
    ss.timeIntegration.numberOfSteps = int(round(t_end / step))
    ss.timeIntegration.endTime = t_end
    ss.timeIntegration.generalizedAlpha.spectralRadius = 0.8
    ss.timeIntegration.verboseMode = 0
    ss.timeIntegration.newton.useModifiedNewton = True
    ss.solutionSettings.writeSolutionToFile = False
    ss.solutionSettings.sensorsWritePeriod = out_dt or step
    ss.displayComputationTime = False
    ss.displayStatistics = False
    ss.linearSolverType = exu.LinearSolverType.EigenSparse
    return ss


def simulate(case: Case, truth: dict, drv: Driver, t_end: float, step: float, out_dt: float | None = None):
    """Integrate the case to ``t_end`` (s); returns (t (n,), labels, positions (n, m, 3) m, info)."""
    import exudyn as exu

    b = build(case, truth, drv)
    mbs, labels, sensors, ccm_sensor = b.mbs, b.labels, b.sensors, b.ccm_sensors
    ss = _settings(exu, t_end, step, out_dt)
    c0 = time.process_time()
    mbs.SolveDynamic(ss)
    cpu = time.process_time() - c0
    data = [mbs.GetSensorStoredData(s) for s in sensors if s is not None]
    t = data[0][:, 0]
    pos = np.zeros((t.size, len(labels), 3))
    it = iter(data)
    for j, s in enumerate(sensors):
        if s is not None:
            pos[:, j] = next(it)[:, 1:4]
    info = {"cpu_s": cpu, "steps": ss.timeIntegration.numberOfSteps, "bodies": b.n_bodies}
    if ccm_sensor is not None:
        r0 = mbs.GetSensorStoredData(ccm_sensor[0])[:, 1]
        r1 = mbs.GetSensorStoredData(ccm_sensor[1])[:, 1]
        info["ccm_phi"] = r1 - r0
    return t, labels, pos, info


def solve_static(case: Case, truth: dict, gravity: bool, tip_force=None, load_steps: int = 10) -> dict:
    """Static equilibrium of the case with the driver at 0 (tests): tip position [m] and CCM angle [rad]."""
    import exudyn as exu

    b = build(case, truth, lambda t: 0.0, gravity=gravity, tip_force=tip_force)
    ss = exu.SimulationSettings()
    ss.staticSolver.numberOfLoadSteps = load_steps
    ss.staticSolver.verboseMode = 0
    ss.solutionSettings.writeSolutionToFile = False
    ss.displayComputationTime = False
    ss.displayStatistics = False
    b.mbs.SolveStatic(ss)
    tip = b.mbs.GetObjectOutputBody(b.tip_body, exu.OutputVariableType.Position, localPosition=b.tip_local)
    out = {"tip_m": np.asarray(tip, float)}
    if b.ccm_sensors is not None:
        r = [b.mbs.GetObjectOutputBody(b.mbs.GetSensor(s)["bodyNumber"], exu.OutputVariableType.Rotation)
             for s in b.ccm_sensors]
        out["ccm_phi"] = float(r[1][0] - r[0][0])
    return out


# ---------------------------------------------------------------------------------------------- camera
def camera(t_sim, pos, labels, drv: Driver, rng, n_cycles: int, t_settle: float, eff: dict):
    """Sample at 400 Hz from a random phase over ``n_cycles`` whole cycles (+ a lead and a tail),
    add 0.9 mm noise per axis and burst dropouts (faster markers drop out more)."""
    from scipy.interpolate import CubicSpline

    # the first mid-upstroke crossing after the settling time: θ where φD crosses 0 going up
    f = drv.f_hz
    lead = rng.uniform(0.1, 0.3) / f
    tail = rng.uniform(0.1, 0.3) / f
    t0 = t_settle + rng.uniform(0, 1) / f
    t_cam = t0 + np.arange(0.0, (n_cycles + 1.0) / f + lead + tail, 1.0 / RATE_HZ)
    if t_cam[-1] > t_sim[-1]:
        raise ValueError(f"simulation ends at {t_sim[-1]:.3f} s before the camera's last frame {t_cam[-1]:.3f} s")
    clean = CubicSpline(t_sim, pos, axis=0)(t_cam)
    if "camera" in eff:
        p = eff["camera"]
        n = np.asarray(p["axis"], float)
        n = n / np.linalg.norm(n)
        a = p["angle_deg"] * DEG
        Kx = np.array([[0, -n[2], n[1]], [n[2], 0, -n[0]], [-n[1], n[0], 0]])
        R = np.eye(3) + math.sin(a) * Kx + (1 - math.cos(a)) * Kx @ Kx
        clean = clean @ R.T + np.asarray(p["shift_mm"]) * 1e-3
    noisy = clean + NOISE_M * rng.standard_normal(clean.shape)
    speed = np.linalg.norm(np.gradient(clean, 1.0 / RATE_HZ, axis=0), axis=-1)
    vmax = max(float(speed.max()), 1e-9)
    for j in range(len(labels)):
        p_start = 0.004 + 0.016 * speed[:, j] / vmax        # ~1–5 % of samples, more at the fast tip
        starts = np.flatnonzero(rng.random(t_cam.size) < p_start)
        for i in starts:
            noisy[i:i + 1 + rng.geometric(0.35), j] = np.nan
    return t_cam - t_cam[0], noisy, clean


def write_c3d(path: Path, t: np.ndarray, labels, pos_m: np.ndarray) -> None:
    """C3D (float, mm) with ezc3d directly; a dropout has residual −1."""
    import ezc3d

    c = ezc3d.c3d()
    c["parameters"]["POINT"]["RATE"]["value"] = [RATE_HZ]
    c["parameters"]["POINT"]["LABELS"]["value"] = list(labels)
    c["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    n, m = pos_m.shape[0], pos_m.shape[1]
    pts = np.ones((4, m, n))
    xyz = np.transpose(pos_m, (2, 1, 0)) * 1e3
    miss = np.isnan(xyz[0])
    pts[:3] = np.where(np.isnan(xyz), 0.0, np.round(xyz, 3))
    c["data"]["points"] = pts
    res = np.zeros((1, m, n))
    res[0][miss] = -1.0
    c["data"]["meta_points"] = {"residuals": res, "camera_masks": np.zeros((7, m, n), dtype=bool)}
    tmp = path.with_suffix(".tmp.c3d")
    c.write(str(tmp))
    os.replace(tmp, path)


def rig_dict(case: Case, rig: dict) -> dict:
    """The ``rig/1`` file a user would write for this benchtop (SPEC §10), nominal values."""
    labels = marker_labels(case)
    d = {"schema": "rig/1", "kind": "benchtop", "name": f"blind {case.name}",
         "spar": {"length_m": SPAR_L, "diameter_m": SPAR_D, "modulus_pa": E_NOM * rig["es_rel"],
                  "density_kg_m3": SPAR_RHO, "beta_s": rig["beta_s"]},
         "ccm": None,
         "markers": {lab: round(label_distance(lab), 4) for lab in labels},
         "gravity": [0.0, 0.0, 9.81], "sample_rate_hz": RATE_HZ, "driver_markers": ["WR", "S020"]}
    if case.kind == "ccm":
        d["ccm"] = {"center_frac": CCM_CENTRE, "length_m": CCM_LEN, "mass_kg": CCM_MASS, "name": "CSA",
                    "cj": {"ks_nm_per_rad": rig["ks"], "ka_rel": rig["ka"], "phi_sc_deg": rig["phisc_deg"],
                           "beta": rig["beta_c"]}}
    return d


# ---------------------------------------------------------------------------------------------- main
def make_case(case: Case, seed: int, n_cycles: int, step: float, out: Path) -> dict:
    rng = np.random.default_rng([seed, CASES.index(case)])
    truth, rig = defaults(case)
    drv = make_driver(rng)
    t_settle = 6.0 / drv.f_hz
    t_end = t_settle + (n_cycles + 2.6) / drv.f_hz
    t, labels, pos, info = simulate(case, truth, drv, t_end, step)
    tc, noisy, clean = camera(t, pos, labels, drv, rng, n_cycles, t_settle, case.effects)
    out.mkdir(parents=True, exist_ok=True)
    write_c3d(out / f"{case.name}.c3d", tc, labels, noisy)
    (out / f"{case.name}.rig.json").write_text(json.dumps(rig_dict(case, rig), indent=1) + "\n")
    entry = {"name": case.name, "kind": case.kind, "category": case.category, "contact": case.contact,
             "recording": f"data/{case.name}.c3d", "rig": f"data/{case.name}.rig.json",
             "truth": {k: truth[k] for k in sorted(truth)}, "rig_nominal": {k: rig[k] for k in sorted(rig)},
             "mis_set": {k: [rig[k], truth[k]] for k in truth if truth[k] != rig[k]},
             "effects": case.truth_effects,
             "driver": {"f_hz": drv.f_hz, "center_deg": drv.c0 / DEG, "amplitude_deg": drv.A / DEG,
                        "second_harmonic_deg": drv.A2 / DEG},
             "noise_mm": NOISE_M * 1e3, "frames": int(tc.size), "cycles": n_cycles,
             "dropout_fraction": float(np.isnan(noisy[..., 0]).mean()),
             "exudyn_cpu_s": round(info["cpu_s"], 2), "exudyn_steps": info["steps"], "step_s": step,
             "bodies": info["bodies"], "seed": seed}
    if "ccm_phi" in info:
        ph = info["ccm_phi"][t >= t_settle]
        entry["ccm_phi_range_deg"] = [float(ph.min() / DEG), float(ph.max() / DEG)]
        entry["contact_fraction"] = float(np.mean(ph < truth["phisc_deg"] * DEG))
    tip = clean[:, -1]
    entry["tip_z_ptp_mm"] = float(np.ptp(tip[:, 2]) * 1e3)
    entry["tip_x_ptp_mm"] = float(np.ptp(tip[:, 0]) * 1e3)
    return entry


def main(argv=None) -> int:
    import warnings

    warnings.filterwarnings("ignore", category=DeprecationWarning)   # Exudyn ≥ 1.12 renamed arguments we keep for 1.9
    os.environ.setdefault("OMP_NUM_THREADS", "1")
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default=None, help="comma-separated case names")
    ap.add_argument("--cycles", type=int, default=25)
    ap.add_argument("--seed", type=int, default=16)
    ap.add_argument("--step", type=float, default=5e-4, help="Exudyn fixed step (s)")
    ap.add_argument("--out", default=str(DATA))
    a = ap.parse_args(argv)
    names = None if a.only is None else set(a.only.split(","))
    bad = (names or set()) - {c.name for c in CASES}
    if bad:
        raise SystemExit(f"--only: unknown case(s) {sorted(bad)}; known: {[c.name for c in CASES]}")
    out = Path(a.out)
    man = {"schema": "blind-manifest/1", "generator": "benchmarks/blind/make.py", "seed": a.seed, "cases": []}
    old = {}
    if MANIFEST.exists() and out == DATA:
        old = {c["name"]: c for c in json.loads(MANIFEST.read_text())["cases"]}
    for case in CASES:
        if names is not None and case.name not in names:
            if case.name in old:
                man["cases"].append(old[case.name])
            continue
        e = make_case(case, a.seed, a.cycles, a.step, out)
        man["cases"].append(e)
        print(f"{case.name:26s} cpu {e['exudyn_cpu_s']:6.1f} s  frames {e['frames']}  dropouts "
              f"{100 * e['dropout_fraction']:.1f} %  tip z {e['tip_z_ptp_mm']:.0f} mm x {e['tip_x_ptp_mm']:.1f} mm"
              + (f"  CCM φ [{e['ccm_phi_range_deg'][0]:.2f}, {e['ccm_phi_range_deg'][1]:.2f}]° contact "
                 f"{100 * e['contact_fraction']:.0f} %" if "contact_fraction" in e else ""), flush=True)
        if out == DATA:
            MANIFEST.write_text(json.dumps(man, indent=1) + "\n")
    if out == DATA:
        MANIFEST.write_text(json.dumps(man, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
