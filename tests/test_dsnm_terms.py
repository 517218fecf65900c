"""The DSNM load terms of solvers/dsnm/terms: each compiled form (KernelTerms, evaluated in the
numba kernel) equals its numpy reference evaluation, and the laws themselves obey closed forms."""
from __future__ import annotations

import math

import numpy as np
import pytest

from solvers.dsnm import build_model, kernel
from solvers.dsnm.simulate import _args, _extra_loads
from solvers.dsnm.terms import (CJTorqueTerm, ContactLawTerm, DistributedForceTerm, JointLawTerm, KernelTerms,
                                MassDampingTerm, SparDragTerm, ccm_spring_index)


def _layout():
    from geometry.wing import layout_from_rig
    from solvers.identify.cases import benchtop_rig

    rig = benchtop_rig(markers=(("S100", 0.10), ("S250", 0.25), ("S475", 0.475), ("S500", 0.50)))
    return layout_from_rig(rig.to_dict())


def _moving_state(model, seed=3, bend=0.0):
    """The model's start state with random link velocities (so drag, damping and friction all act);
    ``bend`` (rad) turns every link after the CCM's joint about the joint's x axis (CJ angle ≈ bend)."""
    rng = np.random.default_rng(seed)
    y = model.y0.copy()
    nb = model.nb
    if bend:
        from scipy.spatial.transform import Rotation

        s = ccm_spring_index(model)
        sp = model.springs[s]
        pivot = np.array([0.0, sp.station_m, 0.0]) + model.wing_root
        R = Rotation.from_rotvec([bend, 0.0, 0.0])
        for k in range(sp.outer, nb):
            if model.links[k].spar != sp.spar:
                continue
            y[3 * k:3 * k + 3] = pivot + R.apply(y[3 * k:3 * k + 3] - pivot)
            p = y[3 * nb + 4 * k:3 * nb + 4 * k + 4]
            qr = (R * Rotation.from_quat([p[1], p[2], p[3], p[0]])).as_quat()
            y[3 * nb + 4 * k:3 * nb + 4 * k + 4] = [qr[3], qr[0], qr[1], qr[2]]
    y[7 * nb:] += rng.normal(scale=2.0, size=6 * nb)
    return y


def _terms():
    """Every compiled term form, on a model with 3R joints, a CJ with contact and a CCM."""
    return {
        "drag": lambda m: SparDragTerm.for_model(m, 2.5),
        "mass_damping": lambda m: MassDampingTerm.for_model(m, 4.0),
        "cj_torque": lambda m: CJTorqueTerm.at_ccm(m, c0=0.01, c1=0.3, c3=2.0, tf=0.008, v0=0.2),
        "poly_twist": lambda m: JointLawTerm.polynomial(m, ccm_spring_index(m), 1, (0.002, 0.5, -3.0, 40.0, 0.0, 900.0)),
        "poly_one_sided": lambda m: JointLawTerm.polynomial(m, ccm_spring_index(m), 0, (0.0, 0.9, 0.0, 30.0),
                                                            one_sided=-1, x0=0.01),
        "pwl_3r": lambda m: JointLawTerm.piecewise_linear(m, 0, 0, (-0.02, 0.0, 0.01, 0.03), (-0.3, 0.05, 0.1, 0.6)),
        "pwl_sweep": lambda m: JointLawTerm.piecewise_linear(m, ccm_spring_index(m), 2, (0.0, 0.1), (-0.1, 0.2), x0=-0.1,
                                                             one_sided=1),
        "damping": lambda m: JointLawTerm.damping(m, ccm_spring_index(m), 0, viscous=0.004, coulomb=0.006, v0=0.5,
                                                  quadratic=0.001),
        "contact": lambda m: ContactLawTerm.for_model(m, ccm_spring_index(m), phi_sc_shift=math.radians(1.0),
                                                      stiffness=0.8, damping=0.003),
        "distributed": lambda m: DistributedForceTerm.for_spar(m, "les", linear=(0.02, 0.01, 0.05),
                                                              quadratic=(0.003, 0.0, 0.008)),
        # off-diagonal: lift-like (along x from the flapping velocity u_z) and a linear cross term
        "distributed_cross": lambda m: DistributedForceTerm.for_spar(
            m, "les", linear=[[0.0, 0.0, 0.01], [0.0, 0.0, 0.0], [-0.02, 0.0, 0.0]],
            quadratic=[[0.0, 0.0, 0.006], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]),
    }


@pytest.mark.parametrize("which", list(_terms()))
def test_compiled_terms_equal_their_numpy_reference(which):
    """ẏ with the term compiled equals ẏ with the term's numpy reference fed to the kernel as external
    loads (to 1e-10 relative); the term changes ẏ measurably in the chosen state."""
    lay = _layout()
    model = build_model(lay, spar_flex=True)
    term = _terms()[which](model)
    # in contact (CJ bent beyond φsc, so contact laws act), random velocities
    psc = float(model.sphisc[ccm_spring_index(model)])
    y = _moving_state(model, bend=psc * 1.6)
    nb = model.nb
    q, _ = kernel.spring_state(y, nb, model.sint, model.sR0)
    assert q[ccm_spring_index(model), 0] / psc > 1.2, "the state must be in contact"
    empty = model.kterms.arrays()
    ref = build_model(lay, spar_flex=True).add_term(lambda *a: term(*a))      # Python path
    F, T = _extra_loads(ref, 0.01, y)
    assert np.max(np.abs(F)) + np.max(np.abs(T)) > 1e-5, "the term must act in this state"
    phi = (0.1, 2.0, -30.0)
    z = np.zeros((nb, 3))
    y_py = kernel.rhs(0.01, y, *_args(model), F, T, *empty, *phi, 20.0, 20.0)
    model.add_term(term)
    assert not model.terms and model.compiled_terms == [term]
    y_c = kernel.rhs(0.01, y, *_args(model), z, z, *model.kterms.arrays(), *phi, 20.0, 20.0)
    y_0 = kernel.rhs(0.01, y, *_args(model), z, z, *empty, *phi, 20.0, 20.0)
    assert np.max(np.abs(y_c - y_0)) > 1e-4          # the term changes the accelerations
    scale = np.max(np.abs(y_c))
    assert np.max(np.abs(y_c - y_py)) < 1e-10 * scale, np.max(np.abs(y_c - y_py)) / scale


def test_merged_terms_add_and_keep_their_knots():
    """Several terms merged into one KernelTerms give the sum of their references (knot offsets shift)."""
    lay = _layout()
    model = build_model(lay, spar_flex=True)
    ts = [f(model) for k, f in _terms().items() if k in ("pwl_3r", "pwl_sweep", "poly_twist", "drag", "distributed")]
    y = _moving_state(model, seed=5, bend=0.05)
    ref = build_model(lay, spar_flex=True)
    for t in ts:
        ref.add_term((lambda t: (lambda *a: t(*a)))(t))
        model.add_term(t)
    nb = model.nb
    F, T = _extra_loads(ref, 0.0, y)
    phi = (0.0, 1.0, 0.0)
    empty = KernelTerms.empty().arrays()
    y_py = kernel.rhs(0.0, y, *_args(model), F, T, *empty, *phi, 20.0, 20.0)
    y_c = kernel.rhs(0.0, y, *_args(model), np.zeros((nb, 3)), np.zeros((nb, 3)), *model.kterms.arrays(), *phi,
                     20.0, 20.0)
    assert np.max(np.abs(y_c - y_py)) < 1e-10 * np.max(np.abs(y_c))


def test_joint_laws_follow_their_closed_forms():
    """The laws' numbers: polynomial, piecewise-linear (end segments extended), one-sided gate, damping."""
    model = build_model(_layout(), spar_flex=False)
    s = ccm_spring_index(model)
    p = JointLawTerm.polynomial(model, s, 0, (1.0, 2.0, 0.0, 4.0), x0=0.1)
    assert p.law(np.array([0.3, 0, 0]), np.zeros(3)) == pytest.approx(1 + 2 * 0.2 + 4 * 0.2 ** 3)
    w = JointLawTerm.piecewise_linear(model, s, 1, (0.0, 1.0, 2.0), (0.0, 1.0, 5.0))
    for x, e in ((0.5, 0.5), (1.5, 3.0), (3.0, 9.0), (-1.0, -1.0)):
        assert w.law(np.array([0.0, x, 0.0]), np.zeros(3)) == pytest.approx(e)
    o = JointLawTerm.polynomial(model, s, 0, (0.0, 1.0), one_sided=-1)
    assert o.law(np.array([0.2, 0, 0]), np.zeros(3)) == 0.0
    assert o.law(np.array([-0.2, 0, 0]), np.zeros(3)) == pytest.approx(-0.2)
    d = JointLawTerm.damping(model, s, 2, viscous=0.5, coulomb=0.1, v0=0.2, quadratic=2.0)
    assert d.law(np.zeros(3), np.array([0, 0, -0.3])) == pytest.approx(-0.15 - 0.1 * math.tanh(1.5) - 0.18)
    with pytest.raises(ValueError, match="axis"):
        JointLawTerm.polynomial(model, s, 3, (1.0,))
    with pytest.raises(ValueError, match="knots"):
        JointLawTerm.piecewise_linear(model, s, 0, (0.0, 0.0), (1.0, 2.0))
    with pytest.raises(ValueError, match="spring"):
        JointLawTerm.damping(model, 99, 0, viscous=1.0)
    with pytest.raises(ValueError, match="phi_sc_shift"):
        ContactLawTerm.for_model(model, s, phi_sc_shift=-2 * float(model.sphisc[s]))


def test_contact_shift_moves_the_contact_torque_to_the_new_angle():
    """ContactLawTerm(phi_sc_shift=d) + the kernel's own contact law = the contact law with φsc + d
    (diagonal Ka): the φ-row generalised torque of the spring with the term equals that of a model
    built with φsc + d, at angles beyond, between and before the two contact angles."""
    lay = _layout()
    model = build_model(lay, spar_flex=False)
    s = ccm_spring_index(model)
    psc = float(model.sphisc[s])
    d = 0.3 * psc
    term = ContactLawTerm.for_model(model, s, phi_sc_shift=d)
    ka, k = float(model.sKa[s, 0, 0]), float(model.sK[s, 0, 0])
    assert ka > 0
    for q in (0.5 * psc, 1.1 * psc, 1.2 * psc, 1.5 * psc):
        own = ka * (q - psc) if q / psc > 1 else 0.0
        shifted = ka * (q - psc - d) if q / (psc + d) > 1 else 0.0
        extra = sum(r.law(np.array([q, 0.0, 0.0]), np.zeros(3)) for r in term.rows)
        assert own + extra == pytest.approx(shifted, abs=1e-12 * ka), (q, own, extra, shifted)
    assert k > 0


def test_distributed_force_is_linear_and_quadratic_per_link_axis():
    """A link translating with local velocity u feels −(lin u + quad |u| u)·length per axis."""
    model = build_model(_layout(), spar_flex=False)
    k = 1
    L = model.links[k].s1_m - model.links[k].s0_m
    term = DistributedForceTerm.for_links(model, [k], linear=(0.1, 0.2, 0.3), quadratic=(1.0, 0.0, 2.0))
    nb = model.nb
    A = np.repeat(np.eye(3)[None], nb, axis=0)
    v = np.zeros((nb, 3))
    v[k] = (0.5, -1.0, -2.0)
    F, T = term(0.0, None, A, v, np.zeros((nb, 3)), None, None)
    u = v[k]
    expect = -(np.array([0.1, 0.2, 0.3]) * u + np.array([1.0, 0.0, 2.0]) * np.abs(u) * u) * L
    assert np.allclose(F[k], expect, rtol=1e-12)
    assert np.allclose(np.delete(F, k, axis=0), 0.0)
    with pytest.raises(ValueError, match="linear"):
        DistributedForceTerm.for_links(model, [k], linear=(0.1, 0.2))


def test_distributed_cross_force_is_lift_like():
    """An off-diagonal quadratic coefficient Q_xz gives a force along x from the velocity along z only:
    f_x = −Q_xz |u_z| u_z · length, normal to the motion (no power: f·u = 0 for u along z), and the
    kernel evaluates the same law."""
    model = build_model(_layout(), spar_flex=False)
    k = 1
    L = model.links[k].s1_m - model.links[k].s0_m
    Q = np.zeros((3, 3))
    Q[0, 2] = 0.7
    term = DistributedForceTerm.for_links(model, [k], quadratic=Q)
    nb = model.nb
    A = np.repeat(np.eye(3)[None], nb, axis=0)
    v = np.zeros((nb, 3))
    v[k] = (0.0, 0.0, -2.0)
    F, T = term(0.0, None, A, v, np.zeros((nb, 3)), None, None)
    assert F[k] == pytest.approx([-0.7 * 2.0 * -2.0 * L, 0.0, 0.0], rel=1e-12)
    assert float(F[k] @ v[k]) == pytest.approx(0.0, abs=1e-15)
    v[k] = (1.5, 0.3, 0.0)                       # no velocity along z: no force
    F2, _ = term(0.0, None, A, v, np.zeros((nb, 3)), None, None)
    assert np.allclose(F2, 0.0)
    with pytest.raises(ValueError, match="quadratic"):
        DistributedForceTerm.for_links(model, [k], quadratic=np.zeros((2, 3)))
