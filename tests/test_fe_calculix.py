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


@pytest.mark.slow
@pytest.mark.parametrize("preset", ["fscm474a", "btscm456a"])
def test_reference_design_matches_calculix_at_three_load_levels(preset):
    """Reference designs (coarse mesh), upstroke and downstroke with constant +Mz:
    tip rotations within 5 % before contact, 10 % after (FSCM474A closes its gap in upstroke)."""
    import dataclasses

    from geometry.ccm import design_preset, plain
    from geometry.mesh import mesh_ccm
    from solvers.fe.solver import standard_cases
    # the §5.3 FE solid at the 0.75 mm gap this comparison was set up with (issue 15 moved the
    # default gap to 0.38 mm and made the fscm474a preset the part as made)
    d = dataclasses.replace(plain(design_preset(preset)), gap_m=0.75e-3, clearance_m=0.75e-3)
    mesh = mesh_ccm(d, size_m=4e-3, hinge_size_m=2e-3, gap_size_m=2e-3)
    cases = standard_cases(n_steps=4)
    nat = FESolver(mesh, MAT).run(cases)
    ccx = run_calculix(mesh, cases, MAT)
    for name in ("upstroke", "downstroke"):
        a, b = nat.cases[name], ccx.cases[name]
        assert a.converged and b.converged, (a.status, b.status)
        tol = 0.10 if a.contact_nodes else 0.05
        for i in (2, 3, 4):
            assert a.curve[i, 1] == pytest.approx(b.curve[i, 1], rel=tol)      # bending
            assert a.curve[i, 3] == pytest.approx(b.curve[i, 3], rel=2 * tol)  # sweep coupling
