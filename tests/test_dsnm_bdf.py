"""The compiled BDF (solvers/dsnm/bdf.py) against scipy's BDF and a converged reference (issue 4 speed work)."""
import numpy as np
import pytest

from geometry.wing import layout_preset
from solvers.dsnm import DivergenceError, build_model, simulate


def _tip(tr):
    return tr.markers([tr.link_s1_m[tr.tip_link]])[:, 0, :]


def test_compiled_bdf_matches_scipy_bdf_and_default_is_within_0_1_mm():
    """Configuration 1, 2 cycles: at rtol 1e-8 the compiled BDF and scipy's BDF (the same model, the
    independent scipy integrator) give the same tip to < 1 µm; at the default tolerances the compiled
    run stays within 0.1 mm (the benchmark's accuracy target) of that converged solution."""
    lay = layout_preset("configuration-1")
    ours = simulate(lay, cycles=2, rtol=1e-8, atol=1e-10)
    scipy_ = simulate(lay, cycles=2, rtol=1e-8, atol=1e-10, method="scipy-BDF")
    assert np.array_equal(ours.t_s, scipy_.t_s)
    assert np.max(np.linalg.norm(_tip(ours) - _tip(scipy_), axis=1)) < 1e-6
    default = simulate(lay, cycles=2)
    e = np.max(np.linalg.norm(_tip(default) - _tip(ours), axis=1))
    assert 0 < e < 1e-4, e
    assert default.max_constraint_error < 1e-4


def test_compiled_bdf_divergence_stops_with_message():
    """An unstable model (negative CJ stiffness) on the compiled path stops with DivergenceError naming
    the time and the worst constraint instead of hanging."""
    m = build_model(layout_preset("csa-40"), spar_flex=False)
    m.sK = -200.0 * m.sK
    with pytest.raises(DivergenceError, match=r"t = .*worst constraint"):
        simulate(m, cycles=3)
