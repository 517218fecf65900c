"""CCM joint super-element: the CJ law (eq. 3.26/3.29), FE-curve law, and its coupling into beams."""
import math

import numpy as np
import pytest

from geometry.joint import CompliantJoint, cj_preset, ks_matrix
from solvers.wingfe.beam import circular_section
from solvers.wingfe.integrate import solve_static
from solvers.wingfe.joint import BilinearLaw, CurveLaw
from solvers.wingfe.model import Structure


def test_bilinear_law_slopes_contact_side_and_continuity():
    cj = CompliantJoint(ks_matrix(4.3, 5.4, 2.7, k_thetaphi=1.2, k_psiphi=2.5), ka_rel=3.93,
                        phi_sc_rad=math.radians(-2.0))
    law = BilinearLaw(cj)
    z = np.zeros(3)
    # before contact: Ks·q exactly
    q = np.array([0.03, 0.01, -0.02])
    T, K, _ = law.torque(q, z)
    assert np.allclose(T, cj.ks_nm_per_rad @ q)
    # on the contact side the bending slope is (1 + ka)·kφφ
    q1, q2 = np.array([-0.08, 0, 0]), np.array([-0.09, 0, 0])
    slope = (law.torque(q2, z)[0][0] - law.torque(q1, z)[0][0]) / (q2[0] - q1[0])
    assert slope == pytest.approx(4.93 * 4.3, rel=1e-9)
    # positive φ (the far side from φsc < 0) never contacts
    assert not law.contact(np.array([0.2, 0, 0])) and law.contact(np.array([-0.05, 0, 0]))
    # static bending path: torque continuous across φsc (θ, ψ at contact from Ks⁻¹)
    c = np.linalg.solve(cj.ks_nm_per_rad, [1.0, 0, 0])
    qa = cj.phi_sc_rad * c / c[0] * (1 - 1e-3)
    qb = cj.phi_sc_rad * c / c[0] * (1 + 1e-3)
    jump = law.torque(qb, z)[0] - law.torque(qa, z)[0]
    assert np.abs(jump[1:]).max() < 1e-12                      # no jump in twist/sweep torque
    assert abs(jump[0]) <= 4.93 * 4.3 * abs(qb[0] - qa[0]) * 1.01  # bending: only the slope
    # damping: β·|K|·q̇ with the post-contact |K|
    qd = np.array([1.0, 0.0, 0.0])
    Tc = law.torque(q2, qd)[0] - law.torque(q2, z)[0]
    Keff = cj.ks_nm_per_rad + cj.ka_rel * cj.ks_nm_per_rad
    assert np.allclose(Tc, cj.beta_s * np.abs(Keff) @ qd)


def _spar_with_joint(law, n_out=4):
    """Stiff straight spar along y: root clamped, joint at 0.1 m, tip at 0.3 m."""
    s = Structure(gravity=(0, 0, 0))
    sec = circular_section(4e-3, 134e9 * 1000, 1600.0)  # ~rigid beams: the joint does all the bending
    a = s.add_node((0, 0, 0))
    b = s.add_node((0, 0.1, 0))
    s.add_beam(a, b, sec)
    c = s.add_node((0, 0.1, 0), share_translation_with=b)
    s.add_joint(b, c, law, np.eye(3))
    prev = c
    for k in range(1, n_out + 1):
        n = s.add_node((0, 0.1 + 0.2 * k / n_out, 0))
        s.add_beam(prev, n, sec)
        prev = n
    s.clamp(a)
    return s.finalize(), b, c, prev


@pytest.mark.parametrize("name", ["ga10-41", "fscm474a"])
def test_joint_element_static_angles_follow_ks_inverse(name):
    """A small tip moment Mx: the joint takes q = Ks⁻¹·(Mx, 0, 0) (coupled twist and sweep)."""
    cj = cj_preset(name)
    law = BilinearLaw(cj)
    s, b, c, tip = _spar_with_joint(law)
    M = 0.5 * abs(cj.phi_sc_rad) * cj.k_phiphi if cj.phi_sc_rad > 0 else 0.01
    M = -min(M, 0.01) if cj.phi_sc_rad > 0 else M  # stay on the side without contact
    q = solve_static(s, lambda q: s.moment_load(q, tip, [M, 0, 0]), n_load_steps=2)
    from solvers.wingfe.joint import joint_q
    qj = joint_q(q[s.dof[b, 3:]], q[s.dof[c, 3:]], np.eye(3))
    expect = np.linalg.solve(cj.ks_nm_per_rad, [M, 0, 0])
    assert np.allclose(qj, expect, rtol=2e-2, atol=2e-4 * abs(expect[0]))
    assert abs(qj[1]) > 0.05 * abs(qj[0]) and abs(qj[2]) > 0.05 * abs(qj[0])  # genuinely coupled


def test_joint_element_contact_makes_bending_stiffer():
    cj = CompliantJoint(ks_matrix(2.0, 20.0, 20.0), ka_rel=3.0, phi_sc_rad=math.radians(-2.0))
    s, b, c, tip = _spar_with_joint(BilinearLaw(cj))
    from solvers.wingfe.joint import joint_q

    def phi(M):
        q = solve_static(s, lambda q: s.moment_load(q, tip, [M, 0, 0]), n_load_steps=4)
        return joint_q(q[s.dof[b, 3:]], q[s.dof[c, 3:]], np.eye(3))[0]

    M = 0.2
    up, down = phi(M), phi(-M)
    assert up == pytest.approx(M / 2.0, rel=1e-2)
    phisc = math.radians(-2.0)
    assert down == pytest.approx(phisc + (-M - 2.0 * phisc) / 8.0, rel=2e-2)
    assert abs(down) < 0.6 * abs(up)  # asymmetric: stiff after contact


def test_curve_law_reproduces_tabulated_fe_curve():
    phi = np.radians([-4.0, -2.0, 0.0, 3.0, 6.0])
    mx = np.array([-0.5, -0.1, 0.0, 0.1, 0.2])
    law = CurveLaw(phi, mx, 0.1 * phi, -0.05 * phi, 5.0, 3.0)
    s, b, c, tip = _spar_with_joint(law)
    from solvers.wingfe.joint import joint_q
    for M in (0.15, -0.3):
        q = solve_static(s, lambda q: s.moment_load(q, tip, [M, 0, 0]), n_load_steps=3)
        qj = joint_q(q[s.dof[b, 3:]], q[s.dof[c, 3:]], np.eye(3))
        assert qj[0] == pytest.approx(np.interp(M, mx, phi), rel=1e-2)
        assert qj[1] == pytest.approx(0.1 * qj[0], rel=3e-2)
        assert qj[2] == pytest.approx(-0.05 * qj[0], rel=3e-2)
    with pytest.raises(ValueError, match="increasing"):
        CurveLaw(phi[::-1], mx, phi, phi, 1.0, 1.0)


def test_curve_law_from_an_fe_response_shape():
    """The CCM FE room's CCMResponse layout: cases[...].curve rows [moment, φ, θ, ψ] (rad),
    row 0 the preloaded state; the law takes each path relative to it."""
    from types import SimpleNamespace
    m = np.linspace(0, 0.6, 7)
    up = np.column_stack([m, 0.1 * m + 0.01, 0.02 * m, 0.05 * m + 0.003])      # flexible side
    dn = np.column_stack([-m, -0.02 * m + 0.01, -0.004 * m, -0.01 * m + 0.003])  # stiff (contact)
    resp = SimpleNamespace(cases={"upstroke": SimpleNamespace(curve=up), "downstroke": SimpleNamespace(curve=dn)})
    law = CurveLaw.from_response(resp, 5.0, 3.0)
    z = np.zeros(3)
    T, K, _ = law.torque(np.array([0.03, 0.0, 0.0]), z)
    assert T[0] == pytest.approx(0.3, rel=1e-9) and K[0, 0] == pytest.approx(10.0)
    assert T[1] == pytest.approx(-5.0 * 0.2 * 0.03) and T[2] == pytest.approx(-3.0 * 0.5 * 0.03)
    T, K, _ = law.torque(np.array([-0.006, 0.0, 0.0]), z)
    assert T[0] == pytest.approx(-0.3, rel=1e-9) and K[0, 0] == pytest.approx(50.0)  # 5× stiffer side
