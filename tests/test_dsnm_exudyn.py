"""Independent engine: the same benchtop model in Exudyn (issue 4 acceptance)."""
import numpy as np
import pytest
from scipy.interpolate import interp1d

from geometry.wing import layout_preset
from solvers.dsnm import build_model, simulate

exudyn = pytest.importorskip("exudyn")
from solvers.dsnm.exudyn_model import simulate_exudyn  # noqa: E402


def _compare(spar_flex, cycles=5, step=2e-4):
    lay = layout_preset("csa-40")
    # contact at −3° (instead of CSA's −14°) so the bilinear branch is exercised at this driver amplitude
    m = build_model(lay, spar_flex=spar_flex, params={"phi_sc": np.radians(-3.0)})
    T = 1 / lay.driver.frequency_hz
    st = [s for _, s in lay.markers if s > 0]
    te, pe = simulate_exudyn(m, cycles * T, step=step, stations_m=st)
    tr = simulate(m, cycles=cycles, rtol=1e-8, atol=1e-10, samples_per_cycle=400)
    ours = interp1d(tr.t_s, tr.markers(st), axis=0)(np.clip(te, 0, tr.t_s[-1]))
    rms = np.sqrt(np.mean(np.sum((ours - pe) ** 2, axis=-1), axis=0))
    span = np.ptp(pe[:, -1, 2])
    return 100 * rms / lay.half_span_m, span, tr


def test_exudyn_rigid_links_bilinear_cj_tip_within_half_percent():
    """Rigid links, one bilinear CJ (CSA, contact moved to −3°), prescribed driver, gravity: every
    marker (tip included) within 0.5 % of the half span RMS over 5 cycles."""
    pct, span, tr = _compare(False)
    assert span > 0.2                           # the tip really flaps (metres of z travel)
    assert np.any(tr.q_rad[:, 0, 0] < np.radians(-4))   # and the joint goes into contact
    assert np.max(pct) < 0.5, pct


@pytest.mark.slow
def test_exudyn_with_3r_spar_joints():
    """The same with the 3R equivalent spar joints (9 links / 21 DOF)."""
    pct, span, tr = _compare(True, step=1e-4)
    assert np.max(pct) < 0.5, pct


@pytest.mark.slow
def test_exudyn_configuration_1_spatial():
    """Configuration 1 (LES with GA10-41 and 3R joints, DS with collar; 12 links, 3D motion, coupled
    bilinear CJ that goes into contact) built independently in Exudyn (spherical joints, 3D spring law in
    a connector user function, collar as a generic joint, index-3 DAE with generalized-α): LES markers
    within 0.02 % of the half span RMS (≈ 0.1 mm) and 0.3 mm max over one cycle. Exudyn's own fixed-step
    error at 2e-4 s is ≈ 0.06 mm (0.17 mm at 4e-4 s, second order); ours is converged (rtol 1e-8)."""
    lay = layout_preset("configuration-1")
    m = build_model(lay)
    T = 1 / lay.driver.frequency_hz
    st = [0.1, 0.2, 0.3, 0.4, lay.les_reach_m]
    te, pe = simulate_exudyn(m, T, step=2e-4, stations_m=st)
    tr = simulate(m, cycles=1, rtol=1e-8, atol=1e-10, samples_per_cycle=400)
    ours = interp1d(tr.t_s, tr.markers(st), axis=0)(np.clip(te, 0, tr.t_s[-1]))
    d = np.linalg.norm(ours - pe, axis=-1)
    rms_pct = 100 * np.sqrt(np.mean(d ** 2, axis=0)) / lay.half_span_m
    k = m.cj_springs()[0]
    assert np.max(tr.q_rad[:, k, 0]) > m.sphisc[k] > 0          # the CJ goes into contact
    assert np.ptp(pe[:, -1, 2]) > 0.3 and np.ptp(pe[:, -1, 0]) > 1e-3   # flaps and sweeps (3D)
    assert np.max(rms_pct) < 0.02 and np.max(d) < 3e-4, (rms_pct, np.max(d))
