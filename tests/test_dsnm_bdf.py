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


# ---- issue 16: a recording's Fourier driver and the load terms compiled; the cost bound

def _benchtop(spar_flex: bool, **terms):
    """The benchtop CCM rig's model driven by a 2-harmonic Fourier series (a recording's driver type)."""
    from geometry.wing import layout_from_rig
    from solvers.identify.cases import benchtop_rig
    from solvers.kinematics.cycles import FourierSeries

    rig = benchtop_rig(markers=(("S100", 0.10), ("S250", 0.25), ("S475", 0.475), ("S500", 0.50)))
    drv = FourierSeries(4.3, np.array([0.02, 0.5, 0.05]), np.array([0.0, 0.04, 0.03]), t0_s=0.01)
    return build_model(layout_from_rig(rig.to_dict()), spar_flex=spar_flex, driver=drv.as_driver(),
                       frequency_hz=4.3), drv


def test_fourier_driver_compiled_equals_its_python_triple():
    """The compiled driver (bdf._drv of driver_array) gives FourierSeries.triple's φ, φ̇, φ̈ to 1e-12."""
    from solvers.dsnm import bdf

    _m, drv = _benchtop(False)
    arr = bdf.driver_array(drv.as_driver())
    assert arr is not None and bdf.driver_array(drv) is not None and bdf.driver_array(lambda t: (0, 0, 0)) is None
    for t in np.linspace(0.0, 0.5, 17):
        got = np.array(bdf._drv(float(t), arr))
        want = np.array(drv.triple(t))
        assert np.allclose(got, want, rtol=1e-12, atol=1e-12), (t, got, want)


@pytest.mark.slow
def test_steady_cycle_with_fourier_driver_and_terms_compiled_equals_the_python_path():
    """A steady cycle of the 3R benchtop with a Fourier driver, drag, CJ friction + cubic stiffness and a
    one-sided piecewise-linear joint law: the compiled BDF (driver and terms in machine code) and scipy's
    BDF with every term and the driver as Python callables agree within 2 µm at the markers."""
    from solvers.dsnm.simulate import _compilable
    from solvers.dsnm.terms import CJTorqueTerm, JointLawTerm, SparDragTerm, ccm_spring_index

    def run(python: bool):
        m, drv = _benchtop(True)
        s = ccm_spring_index(m)
        for t in (SparDragTerm.for_model(m, 2.0), CJTorqueTerm.at_ccm(m, tf=0.008, c3=5.0),
                  JointLawTerm.piecewise_linear(m, s, 0, (0.0, 0.02, 0.05), (0.0, 0.004, 0.03), one_sided=1)):
            m.add_term((lambda term: (lambda *a: term(*a)))(t) if python else t)
        if python:
            m.driver = lambda t, d=drv: d.triple(t)         # an arbitrary Python driver
        assert _compilable(m) is (not python)
        return simulate(m, cycles=None, rtol=1e-8, atol=1e-10, min_cycles=4, steady_tol_m=1e-6, max_cycles=12)

    fast, slow = run(False), run(True)
    assert fast.steady and slow.steady
    st = np.array([0.25, 0.5])
    a = fast.markers(st)[fast.cycle_slice(-1)]
    b = slow.markers(st)[slow.cycle_slice(-1)]
    m0, _ = _benchtop(True)
    plain = simulate(m0, cycles=None, rtol=1e-8, atol=1e-10, min_cycles=4, steady_tol_m=1e-6, max_cycles=12)
    c = plain.markers(st)[plain.cycle_slice(-1)]
    assert np.max(np.abs(a - c)) > 5e-4              # the terms matter (> 0.5 mm)
    assert np.max(np.abs(a - b)) < 2e-6, np.max(np.abs(a - b))


def test_warm_start_runs_compiled_with_a_fourier_driver():
    """A warm start (initial_state = the final state of a run) with the Fourier driver stays on the
    compiled path and starts on the steady cycle: its first cycle equals the cold run's last."""
    from solvers.dsnm.simulate import _compilable

    m, _drv = _benchtop(False)
    assert _compilable(m)
    cold = simulate(m, cycles=6, rtol=1e-8, atol=1e-10)
    warm = simulate(m, cycles=1, rtol=1e-8, atol=1e-10, initial_state=cold.final_state())
    a = warm.markers([0.5])[warm.cycle_slice(0)]
    b = cold.markers([0.5])[cold.cycle_slice(-1)]
    assert np.max(np.abs(a - b)) < 2e-5, np.max(np.abs(a - b))


@pytest.mark.parametrize("method", ["BDF", "LSODA"])
def test_a_discontinuous_joint_law_stalls_with_a_named_exception(method):
    """Joint laws built to stall the integrator: an extreme CJ stiffness (1e8 N·m/rad, 6e7× the CJ's)
    stops with SimulationStalled at its step bound, reporting the simulated time reached (early in the
    first cycle) instead of crawling on; a chattering friction law (tanh with v0 = 1e-10 rad/s) stops
    early too (the compiled BDF by a run of steps below the minimum step size, LSODA by either bound).
    Compiled BDF and scipy's LSODA alike."""
    from solvers.dsnm import SimulationStalled
    from solvers.dsnm.terms import JointLawTerm, ccm_spring_index

    m, _drv = _benchtop(False)
    s = ccm_spring_index(m)
    m.add_term(JointLawTerm.polynomial(m, s, 0, (0.0, 1e8)))
    T = 1 / 4.3
    with pytest.raises(SimulationStalled) as ei:
        simulate(m, cycles=3, method=method, rtol=1e-6, atol=1e-8, max_steps_per_cycle=2000)
    e = ei.value
    assert e.reason == "max_steps"
    assert 0 < e.t_s < 0.5 * T and e.t_end_s == pytest.approx(3 * T)
    assert 2000 < e.steps <= 2000 * (e.t_s / T + 1) + 101
    assert f"t = {e.t_s:.6g} s" in str(e)
    # a chattering friction law (tanh with v0 = 1e-10 rad/s): a run of steps below the minimum size
    m2, _ = _benchtop(False)
    m2.add_term(JointLawTerm.damping(m2, s, 0, coulomb=0.5, v0=1e-10))
    with pytest.raises(SimulationStalled) as ei:
        simulate(m2, cycles=3, method=method, rtol=1e-6, atol=1e-8)
    e2 = ei.value
    assert e2.reason in ("min_step", "max_steps") and e2.t_s < 0.5 * T, e2
    if e2.reason == "min_step":
        assert e2.step_s < 2.5e-10 and e2.steps < 200
    import pickle

    back = pickle.loads(pickle.dumps(e2))
    assert back.reason == e2.reason and back.t_s == e2.t_s


def test_cost_bound_leaves_ordinary_runs_alone_and_checks_its_inputs():
    """The default bound does not stop an ordinary run; bad bound values are ValueErrors naming them."""
    m, _ = _benchtop(True)
    tr = simulate(m, cycles=1, rtol=1e-8, atol=1e-10)
    assert tr.cycles_run == 1
    for kw, field in (({"max_steps_per_cycle": 0}, "max_steps_per_cycle"), ({"min_step_s": -1.0}, "min_step_s"),
                      ({"cpu_time_s": 0.0}, "cpu_time_s")):
        with pytest.raises(ValueError, match=field):
            simulate(m, cycles=1, **kw)


def test_compiled_trajectory_post_processing_equals_the_per_sample_reference():
    """simulate()'s post-processing runs compiled (issue 16 speed): the constraint errors, spring
    angles/rates, driver angle and phase times of a trajectory equal the per-sample Python evaluation
    (kernel.constraint_residuals / spring_state / the driver called at each time) to round-off."""
    from solvers.dsnm import bdf, kernel
    from solvers.dsnm.simulate import constraint_errors

    m, drv = _benchtop(True)
    tr = simulate(m, cycles=2)
    n = tr.t_s.size
    Y = np.concatenate([tr.r_m.reshape(n, -1), tr.p.reshape(n, -1), tr.v_m_s.reshape(n, -1),
                        tr.wl_rad_s.reshape(n, -1)], axis=1)
    pe, ve, _ = constraint_errors(m, tr.t_s, Y)
    assert np.allclose(tr.constraint_error, pe, rtol=1e-12, atol=1e-15)
    assert np.allclose(tr.velocity_error, ve, rtol=1e-12, atol=1e-15)
    for k in (0, n // 3, n - 1):
        q, qd = kernel.spring_state(Y[k], m.nb, m.sint, m.sR0)
        assert np.allclose(tr.q_rad[k], q, rtol=1e-12, atol=1e-15)
        assert np.allclose(tr.qd_rad_s[k], qd, rtol=1e-12, atol=1e-15)
    assert np.allclose(tr.driver_rad, [drv.triple(t)[0] for t in tr.t_s], rtol=1e-12, atol=1e-14)
    # phase times: the first sign changes of φDr in each cycle, as a plain loop finds them
    T = 1.0 / 4.3
    ts = np.linspace(0.0, T, 2001)
    ph = np.array([drv.triple(t)[0] for t in ts])
    k = next(i for i in range(2000) if ph[i] >= 0 > ph[i + 1])
    tA = ts[k] + (ts[k + 1] - ts[k]) * ph[k] / (ph[k] - ph[k + 1])
    assert tr.phase_times_s[0, 0] == pytest.approx(tA, rel=1e-12)
    assert tr.phase_times_s[0, 1] == pytest.approx(ts[int(np.argmin(ph))], rel=1e-12)
    # any driver callable (no compiled form) takes the per-time path with the same values
    vals = bdf.driver_values(lambda t: drv.triple(t), tr.t_s[:5])
    assert np.allclose(vals, bdf.driver_values(drv.as_driver(), tr.t_s[:5]), rtol=1e-12, atol=1e-14)


def test_the_compiled_bdf_cache_is_dropped_when_the_kernel_source_changes(tmp_path, monkeypatch):
    """numba keys a function's disk cache on its own file only; bdf.py's functions inline kernel.py's, so
    their entries must go when kernel.py changes (session 11: stale entries crashed with 'descr is NULL')."""
    import hashlib
    from pathlib import Path

    from solvers.dsnm import bdf, kernel

    monkeypatch.setattr(bdf._f._cache, "_cache_path", str(tmp_path))
    for name in ("bdf._f-196.py311.nbi", "bdf._f-196.py311.1.nbc", "kernel._kin-153.py311.nbi"):
        (tmp_path / name).write_bytes(b"x")
    (tmp_path / "bdf.kernel-digest").write_text("digest of an older kernel.py")
    bdf._drop_stale_cache()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bdf.kernel-digest", "kernel._kin-153.py311.nbi"]
    digest = hashlib.sha256(Path(kernel.__file__).read_bytes()).hexdigest()
    assert (tmp_path / "bdf.kernel-digest").read_text() == digest
    (tmp_path / "bdf._f-196.py311.nbi").write_bytes(b"y")          # compiled against this kernel: kept
    bdf._drop_stale_cache()
    assert (tmp_path / "bdf._f-196.py311.nbi").exists()
