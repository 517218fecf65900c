"""Candidates generated from the model's structure (SPEC §11 item 2; issue 16 deliverable 3).

:func:`structural_candidates(layout, ...)` walks the DSNM built from the rig (3R spar joints, the CCM's
compliant joint, the mount, the links) and returns :class:`~.base.Effect` objects, each knowing its
place and axis in a mechanic's words:

* ``compliance@<joint>:<axis>`` — an added compliance at every spring joint about each of its three
  axes (φ flapping about x, θ twist about the spar, ψ sweep about z): K_aa → K_aa / (1 + x), x the
  added compliance relative to the joint's own (x < 0: stiffer). The CCM's flapping stiffness kφφ is
  re-tuned as a nominal parameter already, so that axis is not a candidate;
* ``mount:<axis>`` — a compliant mount about the twist and sweep axes (flapping: the named
  ``clamp_compliance``), spring 1/c with the spar's damping. The DSNM has no translational joint, so
  the mount's three translations are not generated (docs/decisions.md);
* ``mount:skew_psi`` — a compliant mount whose axis is tilted from flapping toward sweep by α (its own
  joint, a candidate from round 1; ``law@mount:phi:skew_*`` turns an accepted mount's axis);
* ``mount:backlash`` — a mount with play about flapping: a compliant mount joint whose elastic torque
  is 0 within ±b and K(q ∓ b) outside (its own joint, so a candidate from round 1);
* ``linkforce@<link>:<dir>:<lin|quad>`` — a distributed force on a spar link, linear (−c v_d) or
  quadratic (−c |v_d| v_d) in the local velocity along the link's x or z axis (per metre of link);
  ``linkforce@<link>:x:quad<z`` — a lift-like force along x from the flapping velocity, −c |v_z| v_z
  (normal to the motion and the spar), on links beyond a quarter of the span;
* ``pointmass@tip`` / ``pointmass@mid-span`` — an added point mass on the spar axis (an inertial
  change of the link holding it, not a load law);
* ``skew@<CCM>:phi-<psi|theta>`` — the CCM hinge's compliant axis tilted from flapping toward sweep
  (twist) by α: K → R K Rᵀ, a bending–sweep (bending–twist) coupling K_φψ (K_φθ);
* ``law@mount:<axis>:<form>`` — corrections to the mount joint's law (cubic, one-sided quadratic on either
  side, Coulomb), relative to its linear torque, and (``skew_psi`` / ``skew_theta``) its compliant axis
  tilted toward sweep / twist; candidates once a mount compliance is in the model (refinements of it);
  ``clamp_compliance+law@mount:phi:cubic`` — the mount with its cubic law as one candidate from the first
  round;
* ``law@<joint>:<form>`` — corrections to the CCM's joint law about flapping: symmetric cubic,
  one-sided quadratic (opening / closing side), a piecewise-linear stiffness change on three knots,
  a contact-stiffness onset (a quadratic instead of the step), contact damping, and damping in
  viscous (= βc, re-tuned), Coulomb and quadratic forms.

The load laws are the DSNM's (:mod:`solvers.dsnm.terms`: ``JointLawTerm``, ``ContactLawTerm``,
``DistributedForceTerm``, ``mount_placement``), compiled; a point mass is a layout change
(``WingLayout.point_masses``), a skew an edit of the built model's stiffness matrix. The DSNM has no
translational joint, so a bearing that gives along z at the pivot is not a candidate (docs/decisions.md).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Mapping, Sequence

import numpy as np

from ..model import ContactLawTerm, DistributedForceTerm, DSNMSetup, JointLawTerm
from ..params import Parameter
from .base import DEG, Effect

__all__ = ["structural_candidates", "is_generated_name", "joint_words", "AXIS_WORDS", "LAW_FORMS", "MOUNT_LAW_FORMS",
           "mount_law_candidates", "LAW_REFINES", "MOUNT_COMPOUND_FORMS", "mount_compound_candidates",
           "skew_matrix", "backlash_law", "LINK_DIR_WORDS"]

#: the spring-joint axes q = (φ, θ, ψ) in a mechanic's words
AXIS_WORDS = ("flapping (about x)", "twist (about the spar, y)", "sweep (about z)")
_AX = ("phi", "theta", "psi")

#: generated-name prefixes (a name with one of these is a structural candidate)
PREFIXES = ("compliance@", "mount:", "linkforce@", "law@", "np@", "pointmass@", "skew@")


def is_generated_name(name: str) -> bool:
    return any(str(name).startswith(p) for p in PREFIXES)


def joint_words(model, k: int) -> str:
    """Where spring joint ``k`` sits, as a mechanic says it."""
    s = model.springs[k]
    if s.kind == "cj":
        return f"the CCM hinge ({1000 * s.station_m:.0f} mm from the root)"
    if s.kind == "root":
        return f"the mount ({1000 * s.station_m:.0f} mm from the root)"
    return f"the spar at {1000 * s.station_m:.0f} mm from the root (3R bending joint {s.name})"


# ----------------------------------------------------------------------------- generator
def _stiffness_hook(spring: str, pname: str, change):
    """A DSNM hook that, when parameter ``pname`` is not 0, replaces the 3×3 stiffness matrix K of spring
    joint ``spring`` of the built model by ``change(K copy, value)``."""
    def hook(st: DSNMSetup, v: Mapping[str, float]) -> None:
        x = float(v.get(pname, 0.0))
        if x == 0.0:
            return

        def edit(m):
            j = m.spring_index(spring)
            m.sK[j] = change(np.array(m.sK[j], dtype=float), x)
        st.add_edit(edit)
    return hook


def _compliance_effect(model, k: int, a: int) -> Effect:
    sp = model.springs[k]
    name = f"compliance@{sp.name}:{_AX[a]}"
    pn = f"{name}.x"
    where = joint_words(model, k)

    def soften(K: np.ndarray, x: float, _a=a) -> np.ndarray:
        K[_a, _a] = K[_a, _a] / (1.0 + x)
        return K

    hook = _stiffness_hook(sp.name, pn, soften)

    return Effect(name, f"added compliance at {where} in {AXIS_WORDS[a]}",
                  f"The joint at {where} is softer (or stiffer) in {AXIS_WORDS[a]} than the model's "
                  f"stiffness: a loose fit, a crack, a glue line or a different lay-up there.",
                  f"Spring stiffness K_{_AX[a]} of joint {sp.name} → K/(1 + x) (x: added compliance relative "
                  "to the joint's own).",
                  (Parameter(pn, -0.6, 6.0, 0.0, probe=0.3, label=f"x ({sp.name} {_AX[a]})", unit=""),),
                  f"outboard of {where}, in the plane of {AXIS_WORDS[a]}, in proportion to the joint moment",
                  dsnm=hook, place=where, axis=AXIS_WORDS[a], kind="structural")


def _mount_effect(a: int) -> Effect:
    from .clamp import add_mount_joint

    name = f"mount:{_AX[a]}"
    pn = f"mount_{_AX[a]}_compliance_rad_per_nm"

    def hook(st: DSNMSetup, v: Mapping[str, float], _a=a, _p=pn) -> None:
        c = float(v.get(_p, 0.0))
        if c > 0:
            add_mount_joint(st, c, axis=_a)

    return Effect(name, f"mount compliance in {AXIS_WORDS[a]}",
                  f"The spar root turns in its mount about {AXIS_WORDS[a]} under the root moment.",
                  f"A compliant joint 10 mm from the root: stiffness 1/c about {AXIS_WORDS[a]}, the other axes "
                  "10× stiffer, damping βs.",
                  (Parameter(pn, 1e-3, 0.2, 0.0, probe=0.01, label=f"c ({_AX[a]})", unit="rad/(N·m)",
                             nominal_in_bounds=False),),
                  f"all markers in proportion to span, {AXIS_WORDS[a]}", dsnm=hook,
                  place="the mount (clamp at the wing root)", axis=AXIS_WORDS[a], kind="structural",
                  expensive=True)


#: a link force's direction in a mechanic's words (link axes: x fore-aft, z the flapping direction)
LINK_DIR_WORDS = {0: "fore-aft (along x, link axes)", 2: "flapping (along z, link axes)"}


def _linkforce_effect(model, k: int, d: int, quad: bool, from_axis: int | None = None) -> Effect:
    """A distributed force on link ``k`` along link axis ``d``, linear or quadratic in the velocity
    along ``from_axis`` (default ``d``: a drag-like force resisting that velocity; ``from_axis`` ≠ d:
    a force normal to the velocity, lift-like — f_d = −c |u_j| u_j, j = from_axis)."""
    L = model.links[k]
    form = "quad" if quad else "lin"
    j = d if from_axis is None else int(from_axis)
    name = f"linkforce@{L.name}:{'xyz'[d]}:{form}" + ("" if j == d else f"<{'xyz'[j]}")
    pn = f"{name}.c"
    where = f"the spar between {1000 * L.s0_m:.0f} and {1000 * L.s1_m:.0f} mm from the root (link {L.name})"
    dirw = LINK_DIR_WORDS[d]
    probe = 0.5 if quad else 0.05

    def hook(st: DSNMSetup, v: Mapping[str, float], _k=k, _d=d, _j=j, _q=quad, _p=pn) -> None:
        c = float(v.get(_p, 0.0))
        if c != 0.0:
            mat = np.zeros((3, 3))
            mat[_d, _j] = c
            kw = {"quadratic": mat} if _q else {"linear": mat}
            st.add_term(lambda m: DistributedForceTerm.for_links(m, [_k], **kw))

    law = f"{'|v_' + 'xyz'[j] + '|·v_' + 'xyz'[j] if quad else 'v_' + 'xyz'[j]}"
    if j == d:
        title = f"{'quadratic' if quad else 'linear'} distributed force on {where}, {dirw}"
        mech = (f"Something resists the motion of {where} in its {dirw} direction, "
                f"{'with the square of' if quad else 'in proportion to'} the local velocity.")
        sig = f"outboard of {where}, {dirw}, at mid-stroke"
    else:
        title = (f"lift-like distributed force on {where}, {dirw}, from the "
                 f"{LINK_DIR_WORDS[j].split(' (')[0]} velocity (along {'xyz'[j]})")
        mech = (f"A force on {where} along {'xyz'[d]} ({dirw}), normal to its motion along {'xyz'[j]} and "
                f"to the spar, {'with the square of' if quad else 'in proportion to'} that velocity: the air "
                "(or a wake, a flag, a cable) pushing the spar sideways as it flaps, like lift.")
        sig = f"outboard of {where}, {dirw}, at mid-stroke, changing sign with the stroke"
    return Effect(name, title, mech,
                  f"Distributed force −c·{law} along the link's {'xyz'[d]} axis (4 stations).",
                  (Parameter(pn, -20.0 * probe, 20.0 * probe, 0.0, probe=probe, label=f"c ({L.name} {'xyz'[d]})",
                             unit="N·s²/m³" if quad else "N·s/m²"),),
                  sig, dsnm=hook, place=where, axis=dirw, kind="structural")


#: the lift-like link forces are candidates on links whose middle lies beyond this fraction of the
#: LES reach: the dynamic pressure grows with the square of the radius, so a link inboard of a
#: quarter of the span carries < 1/16 of the tip's force per metre (and the candidates cost a run each)
LIFT_FROM_REACH = 0.25


# ----------------------------------------------------------------------------- inertia
def _point_mass_effect(model, station_m: float, label: str, upper_kg: float) -> Effect:
    """An added point mass m (kg ≥ 0) on the LES axis at ``station_m``: a change of the DSNM's
    inertia (the link holding the station gets the mass, its CM and transverse inertia move by the
    parallel-axis rule; :func:`solvers.dsnm.model.build_model`), not a load law."""
    name = f"pointmass@{label}"
    pn = f"{name}.kg"
    mm = 1000 * station_m
    where = (f"the spar tip ({mm:.0f} mm from the root)" if label == "tip"
             else f"the spar at {mm:.0f} mm from the root ({label})")

    def hook(st: DSNMSetup, v: Mapping[str, float], _s=float(station_m), _p=pn) -> None:
        m = float(v.get(_p, 0.0))
        if m > 0.0:
            st.layout = replace(st.layout, point_masses=tuple(st.layout.point_masses) + (("les", _s, m),))

    axis = "its inertia in the flapping motion (along z, vertical)"
    return Effect(name, f"added point mass at {where}, {axis}",
                  f"More mass sits at {where} than the model has (a marker cluster, glue, a fitting): it "
                  "lowers the spar's bending frequency and lags the outboard markers in the flapping "
                  "motion (along z).",
                  f"A point mass m on the spar axis at {mm:.0f} mm added to the link holding it (its CM and "
                  "inertia by the parallel-axis rule).",
                  (Parameter(pn, 0.0, float(upper_kg), 0.0, probe=0.02 * float(upper_kg), label=f"m ({label})",
                             unit="kg", report_scale=1000.0, report_unit="g"),),
                  f"outboard markers, z, lagging the flapping motion, growing towards {where}", dsnm=hook,
                  place=where, axis=axis, kind="structural")


# ----------------------------------------------------------------------------- coupling
def skew_matrix(K: np.ndarray, a: int, b: int, alpha: float) -> np.ndarray:
    """K of a joint whose principal axes are turned by ``alpha`` (rad) in the plane of joint axes a, b:
    R K Rᵀ with R the rotation taking axis a to cos α e_a + sin α e_b (the compliance about axis a
    is then about an axis tilted from a toward b; K_ab = (K_aa − K_bb) sin α cos α for a diagonal K)."""
    c, s = math.cos(alpha), math.sin(alpha)
    R = np.eye(3)
    R[a, a], R[b, a], R[a, b], R[b, b] = c, s, -s, c
    return R @ np.asarray(K, float) @ R.T


def _skew_effect(model, k: int, b: int) -> Effect:
    """The compliant axis of spring joint ``k`` (the CCM hinge) tilted from flapping toward axis b
    (2: sweep, 1: twist) by α: a bending–sweep (bending–twist) coupling K_φb (docs: skew_matrix)."""
    sp = model.springs[k]
    name = f"skew@{sp.name}:phi-{_AX[b]}"
    pn = f"{name}.rad"
    where = joint_words(model, k)
    to = AXIS_WORDS[b]

    hook = _stiffness_hook(sp.name, pn, lambda K, al, _b=b: skew_matrix(K, 0, _b, al))

    axis = f"flapping (about x) coupled with {to}"
    return Effect(name, f"compliance axis of {where} skewed from flapping (about x) toward {to}",
                  f"{where[0].upper() + where[1:]} yields about an axis tilted from flapping (about x) toward "
                  f"{to}: a flapping moment also turns the spar in {to.split(' (')[0]} (a hinge cut or glued "
                  "askew).",
                  f"Stiffness matrix of joint {sp.name} turned by α in the plane of φ and {_AX[b]}: "
                  f"K → R K Rᵀ (coupling K_φ{_AX[b]} = (K_φ − K_{_AX[b]}) sin α cos α).",
                  (Parameter(pn, -0.6, 0.6, 0.0, probe=0.05, label=f"α ({sp.name} φ→{_AX[b]})", unit="rad",
                             report_scale=DEG, report_unit="°"),),
                  f"outboard of {where}, x and z, in proportion to the flapping moment", dsnm=hook,
                  place=where, axis=axis, kind="structural")


def _mount_skew_effect(mount_effect: str, b: int) -> Effect:
    """The compliant axis of the mount joint that ``mount_effect`` puts in, tilted from its axis toward
    joint axis b by α (skew_matrix); a candidate once that mount compliance is in the model."""
    a, _cname = MOUNT_EFFECTS[mount_effect]
    name = f"law@mount:{_AX[a]}:skew_{_AX[b]}"
    pn = f"{name}.rad"
    where = "the mount (clamp at the wing root)"

    def hook(st: DSNMSetup, v: Mapping[str, float], _a=a, _b=b, _p=pn) -> None:
        al = float(v.get(_p, 0.0))
        if al == 0.0:
            return

        def edit(m):
            if not any(s.name == "clamp" for s in m.springs):
                return
            j = m.spring_index("clamp")
            m.sK[j] = skew_matrix(m.sK[j], _a, _b, al)
        st.add_edit(edit)

    axis = f"{AXIS_WORDS[a]} coupled with {AXIS_WORDS[b]}"
    return Effect(name, f"compliance axis of {where} skewed from {AXIS_WORDS[a]} toward {AXIS_WORDS[b]}",
                  f"The mount yields about an axis tilted from {AXIS_WORDS[a]} toward {AXIS_WORDS[b]}: the root "
                  f"moment also turns the spar in {AXIS_WORDS[b].split(' (')[0]}.",
                  f"The mount joint's stiffness matrix turned by α in the plane of {_AX[a]} and {_AX[b]} "
                  "(K → R K Rᵀ).",
                  (Parameter(pn, -0.8, 0.8, 0.0, probe=0.1, label=f"α (mount {_AX[a]}→{_AX[b]})", unit="rad",
                             report_scale=DEG, report_unit="°"),),
                  f"all markers in proportion to span, x and z, where the root moment is large", dsnm=hook,
                  place=where, axis=axis, kind="structural", requires=(mount_effect,), refines=(mount_effect,))


def _mount_skew_joint_effect(b: int = 2) -> Effect:
    """A compliant mount joint of its own (a candidate from round 1) whose compliant axis is tilted from
    flapping toward joint axis b (2: sweep) by α: stiffness 1/c about that axis, the other two 10×
    stiffer (``add_mount_joint``), the matrix turned by α (:func:`skew_matrix`). With c absent there is
    no joint, so α is probed on a mount of the probe compliance (``probe_with``; probed from c = 0, α's
    column was 0 and the mount compliance alone, absorbed by Es, screened Δχ² 0 on the blind mount-skew
    case: 28256 with it, first of the round; docs/decisions.md, issue 16, session 12, sel22)."""
    from .clamp import add_mount_joint

    name = f"mount:skew_{_AX[b]}"
    pc, pa = f"mount_skew_{_AX[b]}_compliance_rad_per_nm", f"mount_skew_{_AX[b]}_rad"
    where = "the mount (clamp at the wing root)"

    def hook(st: DSNMSetup, v: Mapping[str, float], _b=b) -> None:
        c = float(v.get(pc, 0.0))
        if c <= 0.0:
            return
        add_mount_joint(st, c, axis=0)
        al = float(v.get(pa, 0.0))
        if al != 0.0:
            def edit(m):
                j = m.spring_index("clamp")
                m.sK[j] = skew_matrix(m.sK[j], 0, _b, al)
            st.add_edit(edit)

    axis = f"flapping (about x) coupled with {AXIS_WORDS[b]}"
    return Effect(name, f"compliance of {where} about an axis skewed from flapping (about x) toward {AXIS_WORDS[b]}",
                  f"The spar root turns in its mount about an axis tilted from flapping (about x) toward "
                  f"{AXIS_WORDS[b]}: flapping moments also turn the spar in {AXIS_WORDS[b].split(' (')[0]}.",
                  "A compliant joint 10 mm from the root: stiffness 1/c about the flapping axis turned by α toward "
                  f"{_AX[b]}, the other axes 10× stiffer, damping βs (K → R K Rᵀ).",
                  (Parameter(pc, 1e-3, 0.2, 0.0, probe=0.01, label="c (skewed mount)", unit="rad/(N·m)",
                             nominal_in_bounds=False),
                   Parameter(pa, -0.8, 0.8, 0.0, probe=0.1, label=f"α (mount φ→{_AX[b]})", unit="rad",
                             report_scale=DEG, report_unit="°")),
                  "all markers in proportion to span, x and z, where the root moment is large", dsnm=hook,
                  place=where, axis=axis, kind="structural", expensive=True, probe_with=((pc, 0.01),))


#: the dead-band mount's stiffness outside its play when its own compliance is 0: as stiff as the
#: stiffest clamp compliance fitted (its lower bound, 1e-3 rad/(N·m)) — a rigid clamp with play
BACKLASH_RIGID_C = 1e-3


def backlash_law(q: float, k: float, b: float) -> float:
    """The dead-band mount's elastic torque (N·m) at angle q (rad): 0 for |q| ≤ b, k (q ∓ b) outside."""
    return 0.0 if abs(q) <= b else k * (q - math.copysign(b, q))


def _mount_backlash_effect() -> Effect:
    """A mount with play: a compliant mount joint about flapping (stiffness 1/(c0 + c), other axes 10×
    stiffer, damping βs·K) whose elastic torque vanishes within ±b (:func:`backlash_law`): the joint's
    linear spring plus a piecewise-linear correction −K q inside the band, −K b sign q outside
    (``JointLawTerm.piecewise_linear``, compiled). A candidate from round 1 (its own mount joint)."""
    from .clamp import add_mount_joint

    name = "mount:backlash"
    pc, pb = "mount_backlash_compliance_rad_per_nm", "mount_backlash_rad"
    # the play's screening probe, 1 mrad: of the order of the mount's own elastic angle at the probe
    # compliance (root moment ~0.05 N·m × 0.011 rad/(N·m)); at 0.2° the linearised screen is far outside
    # its range and its sign flips (docs/decisions.md, cand21)
    where = "the mount (clamp at the wing root)"

    def hook(st: DSNMSetup, v: Mapping[str, float]) -> None:
        c = max(float(v.get(pc, 0.0)), 0.0)
        b = max(float(v.get(pb, 0.0)), 0.0)
        if c == 0.0 and b == 0.0:
            return
        ct = BACKLASH_RIGID_C + c
        add_mount_joint(st, ct, axis=0)
        if b > 0.0:
            K = 1.0 / ct
            far = max(1.0, 4.0 * b)
            st.add_term(lambda m: JointLawTerm.piecewise_linear(
                m, m.spring_index("clamp"), 0, (-far, -b, b, far), (K * b, K * b, -K * b, -K * b)))

    return Effect(name, f"backlash (play) at {where} in flapping (about x)",
                  "The spar root has play in its clamp about flapping (about x): within ±b it turns freely, "
                  "beyond it the clamp holds it with its stiffness.",
                  f"A compliant joint {1000 * 0.010:.0f} mm from the root about flapping: torque 0 within ±b, "
                  "K (q ∓ b) outside, K = 1/(c0 + c) (c0 = 1e-3 rad/(N·m), a rigid clamp), damping βs·K.",
                  (Parameter(pc, 0.0, 0.2, 0.0, probe=0.01, label="c (mount with play)", unit="rad/(N·m)"),
                   Parameter(pb, 0.0, math.radians(3.0), 0.0, probe=1e-3, label="b (play)", unit="rad",
                             report_scale=DEG, report_unit="°")),
                  "all markers in proportion to span, z, at the stroke transitions (the root moment reverses)",
                  dsnm=hook, place=where, axis=AXIS_WORDS[0], kind="structural", expensive=True,
                  linear_screen=False)


#: joint-law forms at the CCM hinge, about flapping (name → (n params, probe, words, unit))
LAW_FORMS = {
    "cubic": (1, 5.0, "a symmetric cubic stiffening/softening", "N·m/rad³"),
    "quad_closing": (1, 5.0, "a one-sided quadratic stiffness on the closing (contact) side", "N·m/rad²"),
    "quad_opening": (1, 5.0, "a one-sided quadratic stiffness on the opening side", "N·m/rad²"),
    "knots": (3, 0.02, "a piecewise-linear torque change on three knots", "N·m"),
    "contact_quadratic": (1, 20.0, "a quadratic (gradual) contact stiffness", "N·m/rad²"),
    "contact_damping": (1, 0.005, "damping only while in contact", "N·m·s/rad"),
    "coulomb": (1, 0.003, "Coulomb friction", "N·m"),
    "quadratic_damping": (1, 2e-4, "quadratic damping (|q̇| q̇)", "N·m·s²/rad²"),
}


#: the named effects at the CCM hinge whose law a joint-law form corrects in shape (``Effect.refines``): screened
#: beside the named effects once one of them is accepted (the symmetric cubic is the named stiffness
#: nonlinearity itself, Coulomb the named friction: not refinements of them)
LAW_REFINES = {
    "quad_closing": ("stiffness_nonlinearity", "contact_angle_offset"),
    "quad_opening": ("stiffness_nonlinearity", "contact_angle_offset"),
    "knots": ("stiffness_nonlinearity",),
    "contact_quadratic": ("contact_angle_offset",),
    "quadratic_damping": ("joint_friction",),
}


def _law_term(m, k: int, form: str, c: list, side: float, knots: tuple, psc: float):
    """The DSNM term of one joint-law form at spring ``k`` about flapping (``solvers.dsnm.terms``)."""
    if form == "cubic":
        return JointLawTerm.polynomial(m, k, 0, (0.0, 0.0, 0.0, c[0]))
    if form == "quad_closing":
        return JointLawTerm.polynomial(m, k, 0, (0.0, 0.0, side * c[0]), one_sided=int(side))
    if form == "quad_opening":
        return JointLawTerm.polynomial(m, k, 0, (0.0, 0.0, -side * c[0]), one_sided=-int(side))
    if form == "knots":
        ks = sorted((0.0,) + knots)
        vals = {0.0: 0.0, **dict(zip(knots, c))}
        return JointLawTerm.piecewise_linear(m, k, 0, ks, [vals[x] for x in ks])
    if form == "contact_quadratic":
        qsc = float(m.sqsc[k, 0])
        return JointLawTerm._at(m, k, 0, gate="contact", phi_sc=float(m.sphisc[k]), x0=qsc,
                                coeffs=(0.0, 0.0, side * c[0]))
    if form == "contact_damping":
        return ContactLawTerm.for_model(m, k, damping=c[0])
    if form == "coulomb":
        return JointLawTerm.damping(m, k, 0, coulomb=c[0])
    if form == "quadratic_damping":
        return JointLawTerm.damping(m, k, 0, quadratic=c[0])
    raise ValueError(f"joint-law form {form!r} is unknown; allowed: {sorted(LAW_FORMS)}")


def _law_effect(model, k: int, form: str, phi_sc: float) -> Effect:
    sp = model.springs[k]
    n, probe, words, unit = LAW_FORMS[form]
    name = f"law@{sp.name}:{form}"
    where = joint_words(model, k)
    side = -1.0 if phi_sc < 0 else 1.0
    knots = tuple(side * abs(phi_sc) * f for f in (0.5, 1.0, 2.0))
    pnames = tuple(f"{name}.c{i}" for i in range(n))

    def hook(st: DSNMSetup, v: Mapping[str, float], _n=sp.name, _p=pnames, _f=form) -> None:
        c = [float(v.get(p, 0.0)) for p in _p]
        if not any(c):
            return
        st.add_term(lambda m: _law_term(m, m.spring_index(_n), _f, c, side, knots, phi_sc))

    params = tuple(Parameter(p, -30.0 * probe, 30.0 * probe, 0.0, probe=probe, label=f"c{i} ({form})", unit=unit)
                   for i, p in enumerate(pnames))
    return Effect(name, f"{words} at {where}",
                  f"The joint law of {where} in flapping differs from the bilinear CJ law by {words}.",
                  f"Extra torque about flapping at joint {sp.name}: {words}"
                  + (f" (knots at {', '.join(f'{x * DEG:.1f}°' for x in knots)})" if form == "knots" else "") + ".",
                  params, f"outboard of {where}, z, where the joint angle or rate is large", dsnm=hook,
                  place=where, axis=AXIS_WORDS[0], kind="structural", refines=LAW_REFINES.get(form, ()))


#: joint-law forms at the mount joint (name → (words, one_sided, power)): the correction torque
#: relative to the mount's own linear torque at the reference angle :data:`MOUNT_LAW_REF_RAD`
MOUNT_LAW_FORMS = {
    "cubic": ("a symmetric cubic stiffening/softening", 0, 3),
    "quad_pos": ("a one-sided quadratic stiffness for positive flap angles (up)", 1, 2),
    "quad_neg": ("a one-sided quadratic stiffness for negative flap angles (down)", -1, 2),
    "coulomb": ("Coulomb friction", 0, 0),
}
#: the mount laws' reference angle (rad): a correction x adds x·K·q_ref at |q| = q_ref
MOUNT_LAW_REF_RAD = math.radians(1.0)
#: the mount-compliance effects and the axis their joint is compliant about
MOUNT_EFFECTS = {"clamp_compliance": (0, "clamp_compliance_rad_per_nm"),
                 "mount:theta": (1, "mount_theta_compliance_rad_per_nm"),
                 "mount:psi": (2, "mount_psi_compliance_rad_per_nm")}


def _mount_law_effect(mount_effect: str, form: str) -> Effect:
    """A joint-law correction of the mount joint that ``mount_effect`` puts in, about its compliant axis:
    torque x·K·q_ref·f(q/q_ref), K = 1/c the mount's stiffness, f = u³ (cubic), u² on one side
    (quad_pos / quad_neg) or sign(q̇) (Coulomb, tanh-smoothed by the DSNM's law); a candidate only once
    ``mount_effect`` is in the model (``Effect.requires``)."""
    a, cname = MOUNT_EFFECTS[mount_effect]
    words, side, power = MOUNT_LAW_FORMS[form]
    name = f"law@mount:{_AX[a]}:{form}"
    pn = f"{name}.x"
    q0 = MOUNT_LAW_REF_RAD

    def hook(st: DSNMSetup, v: Mapping[str, float], _p=pn, _c=cname, _a=a) -> None:
        x = float(v.get(_p, 0.0))
        c = float(v.get(_c, 0.0))
        if x == 0.0 or c <= 0.0 or not any(getattr(pl.cj, "name", "") == "clamp" for pl in st.layout.placements):
            return
        t = x * q0 / c                 # N·m: the correction at |q| = q_ref
        if power == 0:
            st.add_term(lambda m: JointLawTerm.damping(m, m.spring_index("clamp"), _a, coulomb=t))
        else:
            coeffs = [0.0] * power + [t / q0 ** power]
            st.add_term(lambda m: JointLawTerm.polynomial(m, m.spring_index("clamp"), _a, tuple(coeffs),
                                                          one_sided=side))

    where = "the mount (clamp at the wing root)"
    return Effect(name, f"{words} at {where}",
                  f"The mount's joint law in {AXIS_WORDS[a]} differs from a linear spring by {words}.",
                  f"Extra torque about {AXIS_WORDS[a]} at the mount joint: {words}, x × the mount's linear "
                  f"torque at {math.degrees(q0):g}° at that angle.",
                  (Parameter(pn, -3.0, 3.0, 0.0, probe=0.1, label=f"x (mount {form})", unit=""),),
                  f"all markers in proportion to span, {AXIS_WORDS[a]}, where the mount angle or rate is large",
                  dsnm=hook, place=where, axis=AXIS_WORDS[a], kind="structural", requires=(mount_effect,),
                  refines=(mount_effect,))


def mount_law_candidates() -> list[Effect]:
    """The joint-law corrections of every mount joint a mount-compliance effect can put in, and (for
    the flapping mount, ``clamp_compliance``) its compliant axis skewed toward sweep or twist."""
    return ([_mount_law_effect(m, f) for m in MOUNT_EFFECTS for f in MOUNT_LAW_FORMS]
            + [_mount_skew_effect("clamp_compliance", b) for b in (2, 1)])


#: the mount laws also offered with their (named) mount compliance as one candidate from the first round
#: (``base.compound``): the symmetric form only — with the one-sided forms too, a one-sided mount law took the
#: CCM's one-sided hardening on the blind suite (docs/decisions.md, issue 16, session 11, sel21)
MOUNT_COMPOUND_FORMS = ("cubic",)


def mount_compound_candidates() -> list[Effect]:
    """The named mount compliance with its own law (:data:`MOUNT_COMPOUND_FORMS`), each one candidate."""
    from .base import REGISTRY, compound

    return [compound(REGISTRY[m], _mount_law_effect(m, f)) for m in MOUNT_EFFECTS if m in REGISTRY
            for f in MOUNT_COMPOUND_FORMS]


def structural_candidates(layout, *, spar_flex: bool = True, axes: Sequence[int] = (0, 1, 2),
                          link_forces: bool = True) -> list[Effect]:
    """Every structural candidate of the DSNM of ``layout`` (module docstring)."""
    from solvers.dsnm import build_model

    model = build_model(layout, spar_flex=spar_flex)
    out: list[Effect] = []
    ccm = [k for k, s in enumerate(model.springs) if s.kind == "cj"]
    for k, s in enumerate(model.springs):
        for a in axes:
            if s.kind == "cj" and a == 0:
                continue               # the CCM's kφφ is a re-tuned nominal parameter
            out.append(_compliance_effect(model, k, a))
    for a in (1, 2):
        out.append(_mount_effect(a))
    out.append(_mount_backlash_effect())
    out.append(_mount_skew_joint_effect(2))
    out += mount_law_candidates()
    out += mount_compound_candidates()
    if link_forces:
        for k, L in enumerate(model.links):
            if L.spar != "les":
                continue
            for d in (0, 2):
                for quad in (False, True):
                    out.append(_linkforce_effect(model, k, d, quad))
            if 0.5 * (L.s0_m + L.s1_m) >= LIFT_FROM_REACH * layout.les_reach_m:
                out.append(_linkforce_effect(model, k, 0, True, from_axis=2))   # lift-like: along x from v_z
    les = [L for L in model.links if L.spar == "les"]
    m_les = sum(L.mass_kg for L in les)
    reach = float(layout.les_reach_m)
    out.append(_point_mass_effect(model, reach, "tip", m_les))
    out.append(_point_mass_effect(model, 0.5 * reach, "mid-span", m_les))
    for k in ccm[:1]:
        psc = float(layout.placements[0].cj.phi_sc_rad) if layout.placements else -0.07
        for form in LAW_FORMS:
            out.append(_law_effect(model, k, form, psc))
        for b in (2, 1):
            out.append(_skew_effect(model, k, b))
    return out
