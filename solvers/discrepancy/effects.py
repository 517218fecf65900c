"""The registry of candidate omitted effects (SPEC §11 item 2; issue 8 item 2).

Each :class:`Effect` says, in words, the mechanism, the term it adds to the
model (the DSNM's equations of motion), its parameters with bounds (each with a
value meaning "absent" so models nest), and the residual signature it
predicts. The search (:mod:`solvers.discrepancy.search`) only iterates over
:data:`REGISTRY`; a new effect is added with :func:`register_effect` — no edit
of the search. An effect acts on the DSNM through its ``dsnm`` hook
``hook(setup, values)`` (:class:`~.dsnm_terms.DSNMSetup`: add a load term, change a
DSNM parameter or the layout, transform the driver) and/or an ``output``
transform of the simulated markers (e.g. the camera frame), so effects that act
on the measurement need no new dynamics at all.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Mapping

import numpy as np

from .dsnm_terms import HOOKS

__all__ = ["ParamSpec", "Effect", "REGISTRY", "register_effect", "effect", "NOMINAL_SPECS", "SPAR_SPECS",
           "RIG_KINDS"]


@dataclass(frozen=True)
class ParamSpec:
    """One fitted parameter. ``name`` is a nominal or effect parameter name (SI units, ``unit``);
    ``lower``/``upper`` bound the fit; ``absent`` is its no-effect value; ``probe`` a
    typical size used to compute the predicted signature (``absent + probe`` must lie in the
    bounds). ``absent`` may lie just outside the bounds when the effect cannot be simulated
    continuously down to "off" (a clamp compliance → 0 is an infinitely stiff spring: the fit
    range then starts at a compliance too small to matter); ``report_scale`` and
    ``report_unit`` convert to the unit used in notes (e.g. rad → deg)."""

    name: str
    label: str
    unit: str
    lower: float
    upper: float
    absent: float = 0.0
    probe: float = 0.0
    report_scale: float = 1.0
    report_unit: str = ""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lower) and math.isfinite(self.upper) and self.lower < self.upper):
            raise ValueError(f"ParamSpec {self.name}: bounds [{self.lower}, {self.upper}] must be finite, lower < upper")
        if not math.isfinite(self.absent):
            raise ValueError(f"ParamSpec {self.name}: absent value {self.absent} must be finite")

    def fmt(self, value: float, half_width: float | None = None) -> str:
        u = self.report_unit or self.unit
        u = f" {u}" if u and u != "%" else u
        v = value * self.report_scale
        if half_width is None or not math.isfinite(half_width):
            return f"{self.label} = {v:.3g}{u}"
        return f"{self.label} = {v:.3g} ± {abs(half_width * self.report_scale):.2g}{u} (95 %)"


@dataclass(frozen=True)
class Effect:
    """A candidate omitted effect (module docstring).

    name: registry key; title: short noun phrase for notes; mechanism: what
    physically happens; term: the model term it adds (equation in words);
    params: fitted parameters; signature: the residual it predicts, in words;
    rivals: names of effects whose refit must be shown alongside (so a
    report can say why this one wins, e.g. drag vs damping);
    output: optional transform ``(markers (K,M,3), values) -> markers`` applied
    to simulated markers (measurement effects); needs_simulation: False when
    the effect only transforms the output (screening is then free); expensive:
    its simulations cost far more (3R chain), so it is refitted as a rival only when
    its own signature already predicts a significant gain; dsnm: ``hook(setup, values)``
    putting the effect into a :class:`~.dsnm_terms.DSNMSetup` (None: output-only effect);
    applies_to: the rig kinds it is a candidate for — "ccm" (a spar with a CCM, rigid-link
    baseline) and/or "solid" (a solid spar, whose baseline model already has the 3R joints).
    """

    name: str
    title: str
    mechanism: str
    term: str
    params: tuple[ParamSpec, ...]
    signature: str
    rivals: tuple[str, ...] = ()
    output: Callable[[np.ndarray, Mapping[str, float]], np.ndarray] | None = None
    needs_simulation: bool = True
    expensive: bool = False
    dsnm: Callable | None = None
    applies_to: tuple[str, ...] = ("ccm", "solid")

    def param_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.params)

    def to_dict(self) -> dict:
        return {"name": self.name, "title": self.title, "mechanism": self.mechanism, "term": self.term,
                "signature": self.signature, "rivals": list(self.rivals), "applies_to": list(self.applies_to),
                "params": [{"name": p.name, "label": p.label, "unit": p.unit, "lower": p.lower,
                            "upper": p.upper, "absent": p.absent} for p in self.params]}


#: the model kinds an effect can apply to (:attr:`Effect.applies_to`)
RIG_KINDS = ("ccm", "solid")

#: the registry the search iterates over (insertion order = tie-break order)
REGISTRY: dict[str, Effect] = {}


def register_effect(e: Effect, *, replace: bool = False) -> Effect:
    """Add ``e`` to :data:`REGISTRY` (ValueError if the name is taken and not ``replace``)."""
    if not isinstance(e, Effect):
        raise ValueError(f"register_effect needs an Effect, got {type(e).__name__}")
    if e.name in REGISTRY and not replace:
        raise ValueError(f"effect {e.name!r} is already registered; pass replace=True to override")
    if not e.params:
        raise ValueError(f"effect {e.name!r} has no parameters; an effect needs at least one")
    if e.dsnm is None and e.output is None:
        raise ValueError(f"effect {e.name!r} has neither a dsnm hook nor an output transform; it would change nothing")
    bad = set(e.applies_to) - set(RIG_KINDS)
    if not e.applies_to or bad:
        raise ValueError(f"effect {e.name!r}: applies_to = {e.applies_to!r}; allowed kinds: {RIG_KINDS}")
    REGISTRY[e.name] = e
    return e


def effect(name: str) -> Effect:
    try:
        return REGISTRY[name]
    except KeyError:
        raise ValueError(f"effect {name!r} is unknown; registered: {sorted(REGISTRY)}") from None


#: the nominal parameters every refit re-tunes (SPEC §7 calibration set for a benchtop CJ)
NOMINAL_SPECS: tuple[ParamSpec, ...] = (
    ParamSpec("ks_nm_per_rad", "kφφ", "N·m/rad", 0.2, 20.0, 1.7),
    ParamSpec("ka_rel", "ka", "", 0.0, 20.0, 3.88, report_scale=100.0, report_unit="%"),
    ParamSpec("phi_sc_rad", "φsc", "rad", math.radians(-30.0), math.radians(-0.3), math.radians(-4.0),
              report_scale=180 / math.pi, report_unit="°"),
    ParamSpec("beta_c_s", "βc", "s", 0.0, 0.03, 0.0028),
)


#: the nominal parameters of a solid-spar benchtop (no CCM): its model has the 3R joints of eq. 3.28
#: (Table 3.1), so the spar's modulus and damping are what every refit re-tunes
SPAR_SPECS: tuple[ParamSpec, ...] = (
    ParamSpec("spar_es_rel", "Es/Enominal", "", 0.2, 5.0, 1.0),
    ParamSpec("spar_beta_s", "βs", "s", 0.0, 0.01, 0.001),
)


def _camera(markers: np.ndarray, v: Mapping[str, float]) -> np.ndarray:
    g, b = float(v.get("camera_yaw_rad", 0.0)), float(v.get("camera_pitch_rad", 0.0))
    if g == 0 and b == 0:
        return markers
    cg, sg, cb, sb = math.cos(g), math.sin(g), math.cos(b), math.sin(b)
    R = np.array([[cb, 0, sb], [0, 1.0, 0], [-sb, 0, cb]]) @ np.array([[cg, -sg, 0], [sg, cg, 0], [0, 0, 1.0]])
    return markers @ R.T


_DEG = 180 / math.pi

register_effect(Effect(
    "spar_flexibility", "spar flexibility (3R joints)",
    "The carbon spar bends between the root, the CCM and the tip; the model's rigid spar "
    "segments cannot lag or overshoot the driver.",
    "The DSNM's pseudo-rigid-body 3R joints in each spar segment (eq. 3.28, Table 3.1: at 12.5/47.1/86.4 % "
    "of the segment, k = 3.25/2.84/2.95·EsI/Ls, damping βs·k); fitted as the flexibility Enominal/Es "
    "in [0.3, 6] (Es from 22 to 450 GPa).",
    (ParamSpec("spar_flex", "Enominal/Es", "", 0.3, 6.0, 0.0, 1.0),),
    "grows with span beyond each segment root, z, largest just after the stroke transitions "
    "(inertial loads), with a ~20 Hz ring-down",
    rivals=("clamp_compliance",), expensive=True, dsnm=HOOKS["spar_flexibility"], applies_to=("ccm",)))

register_effect(Effect(
    "aero_drag", "aerodynamic drag on the spar",
    "Air resists the spar's motion normal to its axis; the force grows with the square of the "
    "local normal velocity, so it is largest at the tip at mid-stroke and vanishes at the transitions.",
    "Blade elements on every spar segment: dF = −½ ρ Cd d |vn| vn ds along the segment normal "
    "(4 stations per link), summed into the generalised forces.",
    (ParamSpec("drag_cd", "Cd", "", 0.0, 8.0, 0.0, 1.2),),
    "outboard markers, z, at mid-stroke (A, C), a phase lag that grows with |velocity|·velocity",
    rivals=("mass_damping", "joint_friction"), dsnm=HOOKS["aero_drag"]))

register_effect(Effect(
    "stiffness_nonlinearity", "stiffness softening/hardening at large angles",
    "The CCM hinge's bending stiffness changes with angle (geometric stiffening of the curved "
    "beam, or material softening of Delrin beyond ~1 % strain).",
    "CJ bending torque ks·(q + κ q³): κ > 0 hardening, κ < 0 softening (tangent ks(1 + 3κq²)).",
    (ParamSpec("stiffness_cubic_1_rad2", "κ", "1/rad²", -15.0, 15.0, 0.0, 3.0),),
    "outboard of the CCM, z, at the largest CJ angles (the open side, near the transitions)",
    rivals=(), dsnm=HOOKS["stiffness_nonlinearity"], applies_to=("ccm",)))

register_effect(Effect(
    "contact_angle_offset", "contact-angle (neutral) offset",
    "The CCM was made or seated with a residual bend, so its unloaded angle is not zero and the "
    "contact gap closes at an angle shifted by the same amount.",
    "CJ law evaluated on q − q0: ks(q − q0) + u((q − q0)/φsc − 1)·ka·ks·(q − q0 − φsc).",
    (ParamSpec("neutral_offset_rad", "q0", "rad", -0.15, 0.15, 0.0, math.radians(1.0),
               report_scale=_DEG, report_unit="°"),),
    "outboard of the CCM, z, a shift through the whole cycle that grows with distance from the CCM",
    rivals=(), dsnm=HOOKS["contact_angle_offset"], applies_to=("ccm",)))

register_effect(Effect(
    "mass_damping", "mass-proportional damping",
    "Losses proportional to the moving mass and its absolute velocity (the Rayleigh mass term the "
    "CJ formulation left out, §3.7: air pumping by the collars, rig losses).",
    "Generalised force −α·M·u̇ (Rayleigh mass term on absolute velocities).",
    (ParamSpec("mass_damping_1_s", "α", "1/s", 0.0, 60.0, 0.0, 2.0),),
    "all markers in proportion to mass and velocity, z, at mid-stroke, linear in velocity",
    rivals=("aero_drag",), dsnm=HOOKS["mass_damping"]))

register_effect(Effect(
    "joint_friction", "joint friction in the CCM",
    "Sliding between the contact faces or in the collars dissipates a constant torque whenever "
    "the hinge moves.",
    "Coulomb torque Tf·tanh(q̇/0.2 rad/s) at the CJ.",
    (ParamSpec("friction_nm", "Tf", "N·m", 0.0, 0.1, 0.0, 0.005),),
    "outboard of the CCM, z, a step at every reversal of the CJ rate (near the transitions)",
    rivals=("mass_damping",), dsnm=HOOKS["joint_friction"], applies_to=("ccm",)))

register_effect(Effect(
    "clamp_compliance", "base/clamp compliance",
    "The spar root turns in its clamp (or the clamp itself bends) under the root moment, so the "
    "spar does not follow the driver arm exactly.",
    "A compliant joint in the DSNM 10 mm from the wing root, between the driven root piece and the "
    "spar: bending torque (θ0 − φD)/c + βs(θ̇0 − φ̇D)/c (twist and sweep 10× stiffer, no contact).",
    (ParamSpec("clamp_compliance_rad_per_nm", "c", "rad/(N·m)", 1e-3, 0.2, 0.0, 0.01),),
    "all markers in proportion to span, z, largest at the stroke transitions (root moment peaks)",
    rivals=("spar_flexibility", "driver_lag"), dsnm=HOOKS["clamp_compliance"]))

register_effect(Effect(
    "driver_lag", "driver lag",
    "The spar root follows the measured driver arm with a delay (linkage play, a camera/driver "
    "synchronisation offset).",
    "Driver input φD(t − τ) instead of φD(t).",
    (ParamSpec("driver_lag_s", "τ", "s", -0.01, 0.01, 0.0, 0.0005, report_scale=1000.0, report_unit="ms"),),
    "all markers in proportion to span, z, largest at mid-stroke (proportional to φ̇D)",
    rivals=("clamp_compliance",), dsnm=HOOKS["driver_lag"]))

register_effect(Effect(
    "camera_misalignment", "camera-frame misalignment",
    "The motion-capture frame is rotated relative to the rig: its x axis is not normal to the "
    "flapping plane.",
    "Recorded markers = R_y(β)·R_z(γ)·model markers (no change to the dynamics).",
    (ParamSpec("camera_yaw_rad", "γ (about z)", "rad", -0.2, 0.2, 0.0, math.radians(0.5),
               report_scale=_DEG, report_unit="°"),
     ParamSpec("camera_pitch_rad", "β (about y)", "rad", -0.2, 0.2, 0.0, math.radians(0.5),
               report_scale=_DEG, report_unit="°")),
    "x axis only, in proportion to span (yaw) or to the flapping z (pitch), through the whole cycle",
    rivals=(), output=_camera, needs_simulation=False))
