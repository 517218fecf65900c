"""Cycle analysis and free-flight kinematics against known synthetic truth."""
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from solvers.identify.synthetic import rigid_spar_cycle, synthesize
from solvers.kinematics.cycles import FourierSeries, ccm_angle, cycle_average, fourier_fit, mid_upstroke_crossings
from solvers.kinematics import freeflight as ff

MARKERS = {"WR": 0.0, **{f"S{d:03d}": d / 1000 for d in range(60, 501, 20)}}  # §3.6.3: 23 spar markers


def _driver(centre_deg=-8.0, amp_deg=28.0, h2_deg=3.0):
    """A driver with a second harmonic, shifted so that τ = 0 is the mid-upstroke crossing."""
    c0, A, A2 = map(math.radians, (centre_deg, amp_deg, h2_deg))
    g = lambda s: c0 + A * np.sin(2 * np.pi * s) + A2 * np.sin(4 * np.pi * s + 0.3)  # noqa: E731
    ss = np.linspace(0, 1, 10001)
    gv = g(ss)
    i = np.flatnonzero((gv[:-1] >= 0) & (gv[1:] < 0))[0]
    s0 = brentq(g, ss[i], ss[i + 1])
    return lambda tau: g(np.asarray(tau, float) + s0)


@pytest.fixture(scope="module")
def synthetic():
    drv = _driver()
    cyc = rigid_spar_cycle(MARKERS, drv)
    S = synthesize(cyc, list(MARKERS), drv, frequency_hz=4.3, n_cycles=20, noise_m=0.9e-3,
                   dropout=0.02, jitter=0.01, seed=3)
    ca = cycle_average(S.recording, ("WR", "S060"), MARKERS, reference_length_m=0.5)
    return S, ca, drv, cyc


def test_driver_angle_rmse_below_0p2_deg(synthetic):
    S, ca, drv, _ = synthetic
    err = ca.driver_rad - drv(ca.tau)
    assert math.degrees(np.sqrt(np.mean(err ** 2))) < 0.2
    # the moving-average driver (before Fourier smoothing) is noisier but unbiased
    assert math.degrees(np.sqrt(np.mean((ca.driver_avg_rad - drv(ca.tau)) ** 2))) < 1.0


def test_flapping_frequency_within_0p1_percent(synthetic):
    S, ca, _, _ = synthetic
    assert ca.n_cycles == 20
    assert abs(ca.frequency_hz / S.frequency_hz - 1) < 1e-3
    # each cycle start found within a few ms despite 3.7° per-sample driver noise
    assert np.max(np.abs(ca.starts_s - S.starts_s)) < 3e-3
    np.testing.assert_allclose(ca.periods_s, S.periods_s, atol=4e-3)


def test_fourier_derivatives_within_2_percent(synthetic):
    S, ca, drv, _ = synthetic
    T = ca.period_s
    h = 1e-5
    d1 = (drv(ca.tau + h) - drv(ca.tau - h)) / (2 * h) / T
    d2 = (drv(ca.tau + 1e-3) - 2 * drv(ca.tau) + drv(ca.tau - 1e-3)) / 1e-6 / T**2
    rel1 = np.sqrt(np.mean((ca.driver_rate_rad_s - d1) ** 2) / np.mean(d1 ** 2))
    rel2 = np.sqrt(np.mean((ca.driver_acc_rad_s2 - d2) ** 2) / np.mean(d2 ** 2))
    assert rel1 < 0.02 and rel2 < 0.02, (rel1, rel2)


def test_resampled_to_800_hz_and_positions_recovered(synthetic):
    S, ca, _, cyc = synthetic
    assert ca.sample_rate_hz == pytest.approx(800.0, rel=0.01)
    err = np.sqrt(np.nanmean(np.sum((ca.positions_m - cyc(ca.tau)) ** 2, axis=-1)))
    assert err < 1.5e-3
    # noise floor: at least the camera noise (0.9 mm per axis → 1.56 mm in 3-D), not wildly more
    assert 1.4e-3 < ca.noise_floor_m < 4e-3
    assert ca.mean_uncertainty_m == pytest.approx(ca.noise_floor_m / math.sqrt(20))


def test_phases_follow_the_driver(synthetic):
    _, ca, drv, _ = synthetic
    fine = np.linspace(0, 1, 20001)
    v = drv(fine)
    assert ca.phase_tau["B"] == pytest.approx(fine[np.argmin(v)], abs=0.01)
    assert ca.phase_tau["D"] == pytest.approx(fine[np.argmax(v)], abs=0.01)
    assert 0 < ca.phase_tau["B"] < ca.phase_tau["C"] < ca.phase_tau["D"] < 1
    assert drv(ca.phase_tau["C"]) == pytest.approx(0.0, abs=math.radians(0.3))


def test_fourier_fit_recovers_harmonics_and_stops_at_noise():
    rng = np.random.default_rng(0)
    tau = rng.uniform(0, 1, 4000)
    y = 0.3 + 0.5 * np.cos(2 * np.pi * tau) - 0.2 * np.sin(6 * np.pi * tau)
    a, b, K = fourier_fit(tau, y + 0.01 * rng.standard_normal(tau.size))
    assert K == 3
    assert a[0] == pytest.approx(0.3, abs=1e-3) and a[1] == pytest.approx(0.5, abs=1e-3)
    assert b[3] == pytest.approx(-0.2, abs=1e-3)
    f = FourierSeries(2.0, a, b)
    assert FourierSeries.from_dict(f.to_dict())(0.123) == pytest.approx(f(0.123))


def test_ccm_angle_from_markers_either_side():
    # a spar kinked by a known angle at 0.2 m: inboard line at φ1, outboard at φ1 + κ
    phi1, kappa = np.radians([10.0, 20.0, -5.0]), np.radians([15.0, -30.0, 2.0])
    d_in, d_out = np.array([0.14, 0.16]), np.array([0.26, 0.28])
    pos = np.zeros((3, 4, 3))
    hinge = 0.2 * np.stack([np.zeros(3), np.cos(phi1), np.sin(phi1)], -1)
    for k, d in enumerate(d_in):
        pos[:, k] = d * np.stack([np.zeros(3), np.cos(phi1), np.sin(phi1)], -1)
    for k, d in enumerate(d_out):
        pos[:, 2 + k] = hinge + (d - 0.2) * np.stack([np.zeros(3), np.cos(phi1 + kappa), np.sin(phi1 + kappa)], -1)
    got = ccm_angle(pos, ["a", "b", "c", "d"], ("a", "b"), ("c", "d"))
    np.testing.assert_allclose(got, kappa, atol=1e-12)


def test_too_few_cycles_is_a_clear_error():
    t = np.arange(100) / 400
    with pytest.raises(ValueError, match="mid-upstroke"):
        mid_upstroke_crossings(t, 0.1 + 0 * t)


# -- free flight -------------------------------------------------------------------------------
BODY = ff.BodyMarkers(head_m=(0.08, 0.0, -0.03), nose_m=(0.18, 0.0, -0.03),
                      lsh_m=(0.10, -0.03, -0.04), rsh_m=(0.10, 0.03, -0.04))


def _body_markers(phi, theta, psi, cm):
    R = ff.dcm_body_from_inertial(phi, theta, psi)
    return cm[:, None, :] + np.einsum("nji,kj->nki", R, BODY.array())


def test_attitude_from_body_markers_matches_known_rotation():
    rng = np.random.default_rng(1)
    n = 200
    phi, theta, psi = rng.uniform(-0.6, 0.6, n), rng.uniform(-1.2, 1.2, n), rng.uniform(-3.1, 3.1, n)
    cm = rng.uniform(-3, 3, (n, 3))
    P = _body_markers(phi, theta, psi, cm)
    a = ff.attitude_from_markers(P[:, 0], P[:, 1], P[:, 2], P[:, 3], BODY)
    wrap = lambda x: (x + np.pi) % (2 * np.pi) - np.pi  # noqa: E731
    for got, want in ((a.roll_rad, phi), (a.pitch_rad, theta), (a.yaw_rad, psi)):
        assert np.degrees(np.max(np.abs(wrap(got - want)))) < 0.1
    np.testing.assert_allclose(a.cm_m, cm, atol=1e-9)
    s = ff.attitude_svd(P, BODY)
    assert np.degrees(np.max(np.abs(wrap(s.pitch_rad - theta)))) < 0.1
    # level-ish flight with 1 mm marker noise: errors of the order of Table 5.6 (1.4°, 2.1°, 1.1°)
    phi, theta = rng.uniform(-0.3, 0.3, n), rng.uniform(-0.3, 0.3, n)
    Pn = _body_markers(phi, theta, psi, cm) + 1e-3 * rng.standard_normal(P.shape)
    an = ff.attitude_from_markers(Pn[:, 0], Pn[:, 1], Pn[:, 2], Pn[:, 3], BODY)
    rms = [np.degrees(np.sqrt(np.mean(wrap(g - w) ** 2)))
           for g, w in ((an.roll_rad, phi), (an.pitch_rad, theta), (an.yaw_rad, psi))]
    assert max(rms) < 2.1, rms


def test_tether_free_flight_test():
    head = np.array([[0, 0, 0.1], [0, 0, -0.1], [0, 0.7, -0.1], [0, 0.1, -0.2]])
    np.testing.assert_array_equal(ff.free_flight_mask(head, 2.0), [False, True, False, True])


def test_five_point_derivative_exact_on_quadratics_and_advance_ratio():
    dt = 1 / 420
    t = np.arange(50) * dt
    y = 3 + 2 * t - 5 * t**2
    d = ff.five_point_derivative(y, dt)
    np.testing.assert_allclose(d[2:-2], 2 - 10 * t[2:-2], atol=1e-9)
    assert np.isnan(d[:2]).all() and np.isnan(d[-2:]).all()
    # level flight at 6 m/s, pitched 10° nose up: J_x = 6 cos10° / (R 2π f)
    v = np.tile([6.0, 0, 0], (3, 1))
    R = ff.dcm_body_from_inertial(np.zeros(3), np.full(3, math.radians(10)), np.zeros(3))
    jx, jz = ff.advance_ratios(v, R, 0.518, 5.8)
    assert jx[0] == pytest.approx(6 * math.cos(math.radians(10)) / (0.518 * 2 * math.pi * 5.8))
    assert jz[0] == pytest.approx(6 * math.sin(math.radians(10)) / (0.518 * 2 * math.pi * 5.8))


def test_uncertainties_reproduce_dissertation_numbers():
    # eq. 5.22 with ε_m = 0.89 mm and markers 44 mm apart ≈ the 2.3° of §3.7.4
    assert math.degrees(ff.angle_uncertainty(0.89e-3, 0.044)) == pytest.approx(2.4, abs=0.15)
    # §5.6.3: stroke 67.6°, T = 0.17 s gives a mean half-stroke rate ≈ 14 rad/s
    u = ff.frequency_uncertainty(math.radians(2.2), math.radians(67.6), 0.17)
    assert u["mean_rate_rad_s"] == pytest.approx(14.0, abs=0.2)
    with pytest.raises(ValueError, match="distance_m"):
        ff.angle_uncertainty(1e-3, 1e-3)


def test_pitch_agility_terms_signs_and_ranges():
    # aerodynamic centre ahead of (x>0) and below (z>0) the CG, small γ, α>0: C3 > 0 (App. D item 3)
    c3, c4 = ff.pitch_agility_terms(0.05, 0.02, 0.0, 1.0, 0.3, 0.2, math.radians(60))
    assert c3 == pytest.approx(0.05 * (1 / 0.3) * (2 * 0.2 * math.sin(math.radians(60)) + 1))
    assert c4 == pytest.approx(-0.02 * 0.2 * (1 - math.cos(math.radians(60)) / 0.3))
    # behind and above: C3 < 0 (statically stable)
    assert ff.pitch_agility_terms(-0.05, -0.02, 0.0, 1.0, 0.3, 0.2, 1.0)[0] < 0
    t = np.arange(10) * 0.1
    c = np.stack([np.sin(t), np.cos(t)], 1)
    r = ff.agility_ranges(c, t, np.array([0.0, 0.5, 1.0]))
    assert r.shape == (2, 2, 2)
    assert r[0, 0, 0] == pytest.approx(0.0) and r[0, 0, 1] == pytest.approx(math.sin(0.4))


def test_apply_averaging_reproduces_the_recordings_smoothing():
    """Noise-free recording of a sharp (high-harmonic) motion: the moving average low-passes it;
    passing the true cycle through the same averaging matches the averaged recording far better."""
    drv = _driver()
    d = np.array(list(MARKERS.values()))

    def cyc(tau):
        phi = drv(tau) + math.radians(3) * np.sin(2 * np.pi * 12 * np.asarray(tau))  # a 12th harmonic wobble
        out = np.zeros(np.shape(phi) + (d.size, 3))
        out[..., 1] = np.cos(phi)[..., None] * d
        out[..., 2] = np.sin(phi)[..., None] * d
        return out

    S = synthesize(cyc, list(MARKERS), drv, frequency_hz=4.3, n_cycles=12, noise_m=0.0, seed=5)
    ca = cycle_average(S.recording, ("WR", "S060"), MARKERS, reference_length_m=0.5)
    truth = cyc(ca.tau)
    raw = np.sqrt(np.mean(np.sum((ca.positions_m - truth) ** 2, -1)))
    same = np.sqrt(np.mean(np.sum((ca.positions_m - ca.apply_averaging(truth)) ** 2, -1)))
    assert same < 0.5 * raw
