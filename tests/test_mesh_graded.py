"""The graded default CCM mesh (issue 17, session 9): fewer DOF than the uniform 2.4 mm mesh it
replaced, at least as fine in the ring, and at least as close to a converged reference.

The default mesh grows from Rt/3.25 in the ring and 1 mm on the gap faces to a 5 mm cap in the
nearly rigid end blocks (before: a 2.4 mm cap, Rt/3 ring). Reference: the 0.6 mm ring and gap
mesh (≈ 110 k DOF), against which the old default was 3–4 % stiff (docs/decisions.md, "CCM
geometry against the text", Mesh bullet). The slow test solves BTSCM456A under the issue-15 probe
(−0.3 N·m bending from zero, pre-contact, Delrin) on the three meshes; bending rotation converges
from below (displacement FE is stiff), so the graded default must lie below the reference within
4 % (the old default: 3.9 %) and not farther from it than the uniform mesh.
"""
import math

import pytest

from geometry.ccm import design_preset, plain
from geometry.mesh import mesh_ccm

def _uniform(d):
    """The default mesh before session 9: 2.4 mm cap, Rt/3 ring, 1 mm gap faces."""
    return mesh_ccm(d, size_m=2.4e-3, hinge_size_m=d.rt_m / 3.0)


@pytest.mark.parametrize("preset", ["btscm456a", "fscm145b"])
def test_graded_default_has_fewer_dof_and_no_coarser_ring(preset):
    d = plain(design_preset(preset))
    g, u = mesh_ccm(d), _uniform(d)
    assert g.dofs < u.dofs, (g.dofs, u.dofs)
    # the saving is in the end blocks, not in the ring: the ring holds at least as many elements
    assert len(g.elem_groups["hinge"]) >= len(u.elem_groups["hinge"])
    assert g.volume_m3() == pytest.approx(u.volume_m3(), rel=1e-3)
    assert g.quality().min_quality > 0.02


@pytest.mark.slow
def test_graded_default_is_at_least_as_close_to_the_reference_as_the_uniform_mesh():
    from solvers.fe.results import LoadCase
    from solvers.fe.solver import FESolver
    d = plain(design_preset("btscm456a"))
    case = LoadCase("probe_bend", (-0.3, 0.0, 0.0), n_steps=2)
    phi = {}
    for name, m in (("graded", mesh_ccm(d)), ("uniform", _uniform(d)),
                    ("reference", mesh_ccm(d, size_m=2.4e-3, hinge_size_m=0.6e-3, gap_size_m=0.6e-3))):
        r = FESolver(m).run_case(case)
        assert r.converged, name
        phi[name] = math.degrees(-r.tip_rad[0])
    err = {k: phi[k] / phi["reference"] - 1.0 for k in ("graded", "uniform")}
    assert -0.04 <= err["graded"] < 0.0, (phi, err)
    assert abs(err["graded"]) <= abs(err["uniform"]), (phi, err)
