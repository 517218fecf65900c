"""Cross-check of the native FE against CalculiX on the same mesh, material, contact and loads.

Skipped only when `ccx` is absent (CI installs calculix-ccx).
"""
import math

import numpy as np
import pytest

from solvers.fe.calculix import ccx_available, run_calculix
from solvers.fe.material import LinearElastic
from solvers.fe.solver import FESolver, LoadCase
from tests.fe_meshes import bar_mesh, hinge_mesh

pytestmark = [pytest.mark.ccx, pytest.mark.skipif(ccx_available() is None, reason="ccx not on PATH")]
MAT = LinearElastic(1.4e9, 0.3)


def _both(mesh, case):
    nat = FESolver(mesh, MAT).run([case]).cases[case.name]
    ccx = run_calculix(mesh, [case], MAT).cases[case.name]
    assert nat.converged, nat.status
    assert ccx.converged, ccx.status
    assert np.allclose(nat.curve[:, 0], ccx.curve[:, 0], rtol=1e-5)
    return nat.curve, ccx.curve


def test_bar_rotations_match_calculix_at_three_load_levels():
    L, B, H = 0.05, 0.004, 0.004
    EI = 1.4e9 * B * H ** 3 / 12
    M = EI * math.radians(40) / L
    nat, ccx = _both(bar_mesh(L, B, H, 0.002), LoadCase("b", (M, 0, 0), n_steps=3))
    for i in (1, 2, 3):
        assert nat[i, 1] == pytest.approx(ccx[i, 1], rel=0.01)


@pytest.mark.slow
def test_hinge_with_contact_matches_calculix_before_and_after_contact():
    nat, ccx = _both(hinge_mesh(size_m=0.002), LoadCase("neg", (-0.3, 0, 0), n_steps=6))
    phi_n, phi_c = nat[:, 1], ccx[:, 1]
    # kink near 5.9 deg: levels 1, 2 are before contact, 4, 5, 6 after
    assert abs(phi_n[2]) < math.radians(6.0) < abs(phi_n[4])
    for i in (1, 2):
        assert phi_n[i] == pytest.approx(phi_c[i], rel=0.05)
    for i in (4, 5, 6):
        assert phi_n[i] == pytest.approx(phi_c[i], rel=0.10)
    # and the post-contact stiffness agrees too (the harder part of the check)
    k_n = (nat[6, 0] - nat[4, 0]) / (phi_n[6] - phi_n[4])
    k_c = (ccx[6, 0] - ccx[4, 0]) / (phi_c[6] - phi_c[4])
    assert k_n == pytest.approx(k_c, rel=0.25)
