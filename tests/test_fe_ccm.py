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
from solvers.fe.solver import FESolver, LoadCase, standard_cases

pytestmark = pytest.mark.slow
COARSE = dict(size_m=4e-3, hinge_size_m=2e-3, gap_size_m=2e-3)


def _solve(design, cases):
    return FESolver(mesh_ccm(design, **COARSE), delrin()).run(cases)


def _btscm(phi_c=84.3, phi_j=121.2, rc=3.4, rt=4.0):
    return CCMDesign.from_deg_mm("btscm", phi_c, phi_j, rc, rt)


@pytest.fixture(scope="module")
def btscm456a():
    return _solve(design_preset("btscm456a"), standard_cases(n_steps=5, which="all"))


def test_btscm_only_bending_is_asymmetric_and_cj_fits(btscm456a):
    r = btscm456a
    for c in r.cases.values():
        assert c.converged, (c.name, c.status)
    up, down = r.cases["bend_pos"], r.cases["bend_neg"]
    assert up.contact_nodes == 0 and down.contact_nodes > 0
    # stiff in -phi after the gap closes
    assert abs(down.tip_rad[0]) < 0.7 * abs(up.tip_rad[0])
    ext = cj_from_response(r)
    assert ext.fit.r2 >= 0.98
    assert ext.fit.phi_sc_rad < 0 and ext.fit.ka_rel > 1.0
    assert ext.joint.mass_kg == pytest.approx(r.mass_kg)
    # phi_j > 90 deg: negative twist in upstroke
    assert r.cases["upstroke"].tip_rad[1] < 0


def test_twist_and_sweep_are_symmetric():
    d = design_preset("btscm456a")
    m = 0.1
    r = _solve(d, [LoadCase(n, v, n_steps=2) for n, v in
                   (("tp", (0, m, 0)), ("tn", (0, -m, 0)), ("sp", (0, 0, m)), ("sn", (0, 0, -m)))])
    assert r.cases["tp"].tip_rad[1] == pytest.approx(-r.cases["tn"].tip_rad[1], rel=0.05)
    assert r.cases["sp"].tip_rad[2] == pytest.approx(-r.cases["sn"].tip_rad[2], rel=0.05)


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
