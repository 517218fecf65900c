"""CCM behaviour the dissertation reports (§2.4, §2.6, §5.3), on coarse meshes of real designs.

Slow: each design is meshed by geometry.mesh.mesh_ccm and solved with the
Delrin law. Sign conventions of SPEC §3–4: +Mx (upstroke) opens the BTSCM gap.
"""
import math

import numpy as np
import pytest

from geometry.ccm import CCMDesign, design_preset
from geometry.mesh import mesh_ccm
from solvers.fe.cj import cj_from_response
from solvers.fe.material import delrin
from solvers.fe.solver import FESolver, LoadCase

pytestmark = pytest.mark.slow
COARSE = dict(size_m=4e-3, hinge_size_m=2e-3, gap_size_m=2e-3)


def _solve(design, cases):
    return FESolver(mesh_ccm(design, **COARSE), delrin()).run(cases)


def _btscm(phi_c=84.3, phi_j=121.2, rc=3.4, rt=4.0):
    # the contact-asymmetry checks below were set up for the 0.75 mm gap of SPEC §3 (the default
    # gap is now the 0.38 mm fitted to Table 5.4's φsc, issue 15); they keep the gap they test
    return CCMDesign.from_deg_mm("btscm", phi_c, phi_j, rc, rt, gap_mm=0.75)


def test_phi_j_above_90_twists_negative_in_upstroke():
    """BTSCM456A (φj = 121.2°): upstroke +Mx with constant +Mz gives θ < 0 (§2.4)."""
    c = _solve(design_preset("btscm456a"), [LoadCase("upstroke", (0.635, 0, 0), (0, 0, 0.1), n_steps=3)]).cases["upstroke"]
    assert c.converged, c.status
    assert c.tip_rad[0] > 0 and c.tip_rad[1] < -0.1 * c.tip_rad[0]


def test_thin_hinge_closes_the_gap_in_downstroke_only():
    """A thin hinge (Rt 2.6 mm) closes its gap under −Mx: stiffer, contact, bilinear with R² ≥ 0.98."""
    r = _solve(_btscm(phi_j=121.2, rc=3.5, rt=2.6),
               [LoadCase("bend_pos", (0.635, 0, 0), n_steps=3), LoadCase("bend_neg", (-0.635, 0, 0), n_steps=6),
                LoadCase("twist", (0, 0.1, 0), n_steps=1), LoadCase("sweep", (0, 0, 0.1), n_steps=1)])
    up, down = r.cases["bend_pos"], r.cases["bend_neg"]
    assert up.converged and down.converged, (up.status, down.status)
    assert up.contact_nodes == 0 and down.contact_nodes > 0
    assert abs(down.tip_rad[0]) < 0.7 * abs(up.tip_rad[0])
    ext = cj_from_response(r)
    assert ext.fit.r2 >= 0.98 and ext.fit.phi_sc_rad < 0 and ext.fit.ka_rel > 1.0


def test_phi_j_90_has_no_bending_twist_coupling():
    r = _solve(_btscm(phi_j=90.0), [LoadCase("up", (0.3, 0, 0), n_steps=3)])
    phi, theta, _ = r.cases["up"].tip_rad
    assert r.cases["up"].converged
    assert abs(theta) < 0.1 * abs(phi)


def test_thinner_hinge_gives_larger_angles_and_stress():
    angles, stress = [], []
    for rt in (4.0, 3.2, 2.6):
        c = _solve(_btscm(rc=3.5, rt=rt), [LoadCase("up", (0.3, 0, 0), n_steps=3)]).cases["up"]
        assert c.converged, c.status
        angles.append(c.tip_rad[0])
        stress.append(c.peak_von_mises_pa)
    assert angles[0] < angles[1] < angles[2]
    assert stress[0] < stress[1] < stress[2]


def test_fscm_downstroke_couples_bending_to_sweep_more_toward_mid_range():
    ratios = []
    for ta in (90.0, 120.0):
        d = CCMDesign.from_deg_mm("fscm", 66.0, 105.0, 3.6, 3.6, theta_a_deg=ta)
        c = _solve(d, [LoadCase("down", (-0.3, 0, 0), n_steps=3)]).cases["down"]
        assert c.converged, c.status
        ratios.append(abs(c.tip_rad[2]) / abs(c.tip_rad[0]))
    assert ratios[1] > ratios[0]
    assert ratios[1] > 0.05


def test_only_bending_is_asymmetric():
    """§2.4/§2.6: twist and sweep respond the same to ±M (within 5 %), bending does not (contact)."""
    r = _solve(_btscm(phi_j=121.2, rc=3.5, rt=2.6),
               [LoadCase("bend_pos", (0.635, 0, 0), n_steps=3), LoadCase("bend_neg", (-0.635, 0, 0), n_steps=6),
                LoadCase("twist_pos", (0, 0.1, 0), n_steps=1), LoadCase("twist_neg", (0, -0.1, 0), n_steps=1),
                LoadCase("sweep_pos", (0, 0, 0.1), n_steps=1), LoadCase("sweep_neg", (0, 0, -0.1), n_steps=1)])
    assert all(c.converged for c in r.cases.values()), {k: c.status for k, c in r.cases.items()}
    phi_up, phi_down = r.cases["bend_pos"].tip_rad[0], r.cases["bend_neg"].tip_rad[0]
    assert abs(phi_down) < 0.7 * abs(phi_up)                      # bending: asymmetric through contact
    for axis, name in ((1, "twist"), (2, "sweep")):
        a, b = r.cases[f"{name}_pos"].tip_rad[axis], r.cases[f"{name}_neg"].tip_rad[axis]
        assert a * b < 0                                           # opposite moments, opposite rotations
        assert abs(abs(a) - abs(b)) < 0.05 * max(abs(a), abs(b)), (name, a, b)


@pytest.mark.parametrize("preset", ["btscm456a", "btscm354b", "fscm474a", "fscm145b"])
def test_cj_bilinear_fit_r2_on_reference_designs(preset):
    """Issue 3: the CJ extraction gives R² ≥ 0.98 on the four reference designs (coarse mesh,
    the same cases as `workbench cj`), with positive stiffnesses (§3.6.2 reports R² ≈ 0.99)."""
    d = design_preset(preset)
    r = _solve(d, [LoadCase("bend_pos", (0.635, 0, 0), n_steps=4), LoadCase("bend_neg", (-0.635, 0, 0), n_steps=4),
                   LoadCase("twist", (0, 0.1, 0), n_steps=1), LoadCase("sweep", (0, 0, 0.1), n_steps=1)])
    assert all(c.converged for c in r.cases.values()), {k: c.status for k, c in r.cases.items()}
    ext = cj_from_response(r, length_m=d.length_m)
    assert ext.fit.r2 >= 0.98, ext.fit
    cj = ext.joint
    assert cj.k_phiphi > 0 and cj.k_thetatheta > 0 and cj.k_psipsi > 0
