"""The effect type and the registry of candidate omitted effects (SPEC §11 item 2).

Each :class:`Effect` says, in words, the mechanism, the term it adds to the
model (the DSNM's equations of motion), its parameters with bounds (each with a
value meaning "absent" so models nest), and the residual signature it
predicts. The search (:mod:`solvers.identify.select`) only iterates over
:data:`REGISTRY`; a new effect is added with :func:`register_effect` — no edit
of the search. An effect acts on the DSNM through its ``dsnm`` hook
``hook(setup, values)`` (:class:`~solvers.identify.model.DSNMSetup`: add a load term, edit the
built model, change a DSNM parameter or the layout, transform the driver) and/or an ``output``
transform of the simulated markers (e.g. the camera frame), so effects that act
on the measurement need no new dynamics at all, and/or a ``mount_motion``: a translation of the
mount (the hub carrying the wing root) that the simulated cycle's own momentum sets — every spar
marker and the driver marker ride on it (:class:`WingCycle`, e.g. a compliant pivot bearing).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Mapping

import numpy as np

from ..params import Parameter

__all__ = ["Effect", "WingCycle", "REGISTRY", "register_effect", "effect", "compound", "NOMINAL_SPECS", "SPAR_SPECS", "SPAR_ES",
           "CCM_SPECS", "RIG_KINDS", "DEG"]

DEG = 180 / math.pi


@dataclass(frozen=True, eq=False)
class WingCycle:
    """The mass distribution of one simulated steady cycle, what a ``mount_motion`` needs: ``tau`` (K,)
    the uniform grid τ = k/K of one cycle (K points, the end point left out), ``first_moment_kg_m`` (K, 3)
    Σ m_i r_i over the DSNM's links (link centres of mass r_i in the mount's frame, m), ``mass_kg`` the
    wing's mass Σ m_i, ``frequency_hz`` the cycle's. Σ m_i r̈_i = d²/dt² of the first moment (spectrally)."""

    tau: np.ndarray
    first_moment_kg_m: np.ndarray
    mass_kg: float
    frequency_hz: float

    @classmethod
    def of(cls, setup) -> "WingCycle":
        """From a :class:`~solvers.identify.model.DSNMSetup` after its ``simulate`` (its last cycle's link
        centres, the links' masses and its driver's frequency)."""
        r, m = np.asarray(setup.cycle_links, float), np.asarray(setup.link_mass, float)
        K = r.shape[0] - 1                     # the links' cycle includes its end point
        return cls(np.arange(K) / K, np.einsum("i,kij->kj", m, r[:-1]), float(np.sum(m)),
                   float(setup.driver.frequency_hz))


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
    putting the effect into a :class:`~solvers.identify.model.DSNMSetup` (None: output-only effect);
    mount_motion: optional ``(cycle: WingCycle, values) -> u (K, 3)`` [m], the mount's translation over the
    simulated cycle (the run unchanged; the spar markers and the driver marker move by u, the wing-root marker
    on the clamped body does not; the driver prior then compares the measured driver angle with the one the
    moving driver marker shows, ``select.Problem.prior_residual``); with ``needs_simulation=False`` it is
    screened without new runs;
    applies_to: the rig kinds it is a candidate for — "ccm" (a spar with a CCM) and/or "solid"
    (a solid spar); both baselines have the spar's 3R joints. place / axis: where it acts and
    about which axis, in a mechanic's words ("the CCM hinge", "flapping (about x)"); kind:
    "named" (a physical mechanism of the library), "structural" (generated from the model's
    joints, links and mount), "compound" (a named effect with its own law, :func:`compound`) or
    "nonparametric" (a regularised generalised force, no name).
    """

    name: str
    title: str
    mechanism: str
    term: str
    params: tuple[Parameter, ...]
    signature: str
    rivals: tuple[str, ...] = ()
    output: Callable[[np.ndarray, Mapping[str, float]], np.ndarray] | None = None
    needs_simulation: bool = True
    expensive: bool = False
    dsnm: Callable | None = None
    applies_to: tuple[str, ...] = ("ccm", "solid")
    place: str = ""
    axis: str = ""
    kind: str = "named"
    penalty: Callable[[Mapping[str, float]], np.ndarray] | None = None
    describe: Callable[[Mapping[str, float]], dict] | None = None
    #: a candidate only once one of these effects is in the model (a joint-law correction of a joint
    #: that an accepted effect puts in, e.g. the mount's); screened with the named effects then
    requires: tuple[str, ...] = ()
    #: a correction of the *shape* of these effects' laws (same place and axis): once one of them is in the
    #: model it is screened and refitted with the named effects, and an accepted one is reported as part
    #: of that effect's finding ("…, its shape corrected by …"), not as an effect of its own
    refines: tuple[str, ...] = ()
    #: ((parameter, value), …) its other parameters take while one parameter is probed in the screen
    #: (default: their no-effect values): a joint law is probed on a joint that exists (compound candidates)
    probe_with: tuple[tuple[str, float], ...] = ()
    #: a compound candidate (:func:`compound`): these effects fitted together as one candidate; once
    #: accepted they enter the model as themselves
    parts: tuple[str, ...] = ()
    mount_motion: Callable[[WingCycle, Mapping[str, float]], np.ndarray] | None = None
    #: False when the linearised screen is known to be a poor predictor of its refit — a response that is
    #: not differentiable at the no-effect value (a dead band: its play's column at a probe of the size of
    #: the joint's own angle predicted Δχ² 3097 for a refit gain of 5212 on the blind mount backlash); such a
    #: structural candidate challenges a named winner from :data:`select.CHALLENGE_NONLINEAR` × its gain
    linear_screen: bool = True

    def param_names(self) -> tuple[str, ...]:
        return tuple(p.name for p in self.params)

    def to_dict(self) -> dict:
        return {"name": self.name, "title": self.title, "mechanism": self.mechanism, "term": self.term,
                "signature": self.signature, "rivals": list(self.rivals), "applies_to": list(self.applies_to),
                "place": self.place, "axis": self.axis, "kind": self.kind, "requires": list(self.requires),
                "refines": list(self.refines),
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
    if e.dsnm is None and e.output is None and e.mount_motion is None:
        raise ValueError(f"effect {e.name!r} has neither a dsnm hook, an output transform nor a mount motion; it "
                         "would change nothing")
    bad = set(e.applies_to) - set(RIG_KINDS)
    if not e.applies_to or bad:
        raise ValueError(f"effect {e.name!r}: applies_to = {e.applies_to!r}; allowed kinds: {RIG_KINDS}")
    REGISTRY[e.name] = e
    return e


def compound(parent: Effect, refinement: Effect) -> Effect:
    """One candidate made of a named effect and a correction of its law's shape that needs it in the model
    (``refinement.requires``, e.g. the mount compliance and its cubic law), screened and refitted together, so
    the effect *with its own law* competes from the first round with effects elsewhere. Its parameters are
    the two effects' own (the same names); the refinement's are screened with the parent's at their probe
    size (``probe_with``: a joint law is probed on a joint that exists)."""
    if parent.name not in refinement.requires:
        raise ValueError(f"compound({parent.name!r}, {refinement.name!r}): the refinement must require its "
                         f"parent; it requires {refinement.requires!r}")

    def hook(st, v, _a=parent.dsnm, _b=refinement.dsnm) -> None:
        for h in (_a, _b):
            if h is not None:
                h(st, v)

    outs = [o for o in (parent.output, refinement.output) if o is not None]

    def output(m, v, _o=tuple(outs)):
        for o in _o:
            m = o(m, v)
        return m

    words = refinement.title.split(" at ")[0]
    return Effect(f"{parent.name}+{refinement.name}", f"{parent.title} with its own law ({words})",
                  f"{parent.mechanism} Its law is not linear: {words}.", f"{parent.term} Plus: {refinement.term}",
                  parent.params + refinement.params, f"{parent.signature}; {refinement.signature}",
                  rivals=parent.rivals, output=output if outs else None,
                  needs_simulation=parent.needs_simulation or refinement.needs_simulation,
                  expensive=parent.expensive or refinement.expensive, dsnm=hook if (parent.dsnm or refinement.dsnm)
                  else None, applies_to=tuple(k for k in parent.applies_to if k in refinement.applies_to),
                  place=parent.place, axis=parent.axis, kind="compound",
                  probe_with=tuple((p.name, p.probe) for p in parent.params), parts=(parent.name, refinement.name))


def effect(name: str) -> Effect:
    try:
        return REGISTRY[name]
    except KeyError:
        raise ValueError(f"effect {name!r} is unknown; registered: {sorted(REGISTRY)}") from None


#: the CJ's nominal parameters every refit re-tunes on a CCM rig (SPEC §7 calibration set for a benchtop CJ)
NOMINAL_SPECS: tuple[Parameter, ...] = (
    Parameter("ks_nm_per_rad", 0.2, 20.0, 1.7, label="kφφ", unit="N·m/rad"),
    Parameter("ka_rel", 0.0, 20.0, 3.88, label="ka", unit="", report_scale=100.0, report_unit="%"),
    Parameter("phi_sc_rad", math.radians(-30.0), math.radians(-0.3), math.radians(-4.0), label="φsc", unit="rad",
              report_scale=180 / math.pi, report_unit="°"),
    Parameter("beta_c_s", 0.0, 0.03, 0.0028, label="βc", unit="s"),
)

#: the spar's modulus, re-tuned on every rig that states the spar (modulus, diameter): the baseline
#: model has the 3R joints of eq. 3.28 (Table 3.1), Es a nominal parameter (SPEC §11)
SPAR_ES = Parameter("spar_es_rel", 0.2, 5.0, 1.0, label="Es/Enominal", unit="")

#: the nominal parameters of a solid-spar benchtop (no CCM): the spar's modulus and damping
SPAR_SPECS: tuple[Parameter, ...] = (
    SPAR_ES,
    Parameter("spar_beta_s", 0.0, 0.01, 0.001, label="βs", unit="s"),
)

#: the nominal parameters of a CCM benchtop: the CJ's and the spar's modulus (its damping βs stays the rig's)
CCM_SPECS: tuple[Parameter, ...] = NOMINAL_SPECS + (SPAR_ES,)
