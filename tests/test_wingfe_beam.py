"""Co-rotational beam element: statics, frequencies and energy vs analytic solutions."""
import numpy as np
import pytest
import scipy.linalg as sla
from scipy.integrate import solve_bvp

from solvers.wingfe.beam import circular_section
from solvers.wingfe.integrate import GenAlpha, integrate, solve_static
from solvers.wingfe.model import Structure

L = 0.5
SEC = circular_section(3.96e-3, 134e9, 1600.0)
EI = SEC.ei2_nm2


def cantilever(n, lumped=True, sec=SEC):
    s = Structure(gravity=(0, 0, 0), lumped=lumped)
    nodes = [s.add_node((0, L * i / n, 0)) for i in range(n + 1)]
    for i in range(n):
        s.add_beam(nodes[i], nodes[i + 1], sec)
    s.clamp(0)
    return s.finalize()


def test_small_tip_load_and_tip_moment_match_beam_theory():
    s = cantilever(8)
    tip = s.dof[8]
    P = 1e-3
    F = np.zeros(s.ndof)
    F[tip[2]] = P
    q = solve_static(s, F, n_load_steps=1)
    assert q[tip[2]] == pytest.approx(P * L ** 3 / (3 * EI), rel=1e-3)
    assert q[tip[3]] == pytest.approx(P * L ** 2 / (2 * EI), rel=1e-3)  # slope: tip moves +z, rotation +x
    M = 1e-3
    q = solve_static(s, lambda q: s.moment_load(q, 8, [M, 0, 0]), n_load_steps=1)
    assert q[tip[2]] == pytest.approx(M * L ** 2 / (2 * EI), rel=1e-3)
    assert q[tip[3]] == pytest.approx(M * L / EI, rel=1e-3)


@pytest.mark.parametrize("alpha", [np.pi / 2, np.pi])
def test_end_moment_bends_cantilever_into_circular_arc(alpha):
    """Pure end moment M = α·EI/L: every point on a circle of radius EI/M (1 %)."""
    n = 16
    s = cantilever(n)
    M = alpha * EI / L
    q = solve_static(s, lambda q: s.moment_load(q, n, [M, 0, 0]), n_load_steps=8)
    R = L / alpha
    centre = np.array([0.0, 0.0, R])
    for i in range(1, n + 1):
        x, _ = s.node_pose(q, i)
        assert np.linalg.norm(x - centre) == pytest.approx(R, rel=1e-2)
        # arc length to node i subtends the angle α·i/n
        ang = np.arctan2(x[1], R - x[2]) % (2 * np.pi)
        assert ang == pytest.approx(alpha * i / n, rel=1e-2)
    x, Rt = s.node_pose(q, n)
    assert x[1] == pytest.approx(R * np.sin(alpha), abs=1e-2 * L)
    assert x[2] == pytest.approx(R * (1 - np.cos(alpha)), rel=1e-2)
    assert np.arctan2(Rt[2, 1], Rt[1, 1]) % (2 * np.pi) == pytest.approx(alpha, rel=1e-2)


def elastica_tip(k):
    """Independent engine: the elastica under a dead tip load P (k = PL²/EI), solve_bvp."""
    def f(s, y):  # y = [θ, κ, x, z]
        return np.vstack([y[1], -k * np.cos(y[0]), np.cos(y[0]), np.sin(y[0])])

    def bc(ya, yb):
        return np.array([ya[0], yb[1], ya[2], ya[3]])

    ss = np.linspace(0, 1, 101)
    y0 = np.zeros((4, ss.size))
    y0[2] = ss
    sol = solve_bvp(f, bc, ss, y0, tol=1e-8)
    assert sol.success
    return sol.y[2, -1], sol.y[3, -1], sol.y[0, -1]


def test_large_tip_load_matches_elastica():
    k = 3.0
    along, down, rot = elastica_tip(k)
    n = 16
    s = cantilever(n)
    F = np.zeros(s.ndof)
    F[s.dof[n, 2]] = k * EI / L ** 2
    q = solve_static(s, F, n_load_steps=6)
    x, R = s.node_pose(q, n)
    assert x[1] / L == pytest.approx(along, rel=1e-2)
    assert x[2] / L == pytest.approx(down, rel=1e-2)
    assert np.arctan2(R[2, 1], R[1, 1]) == pytest.approx(rot, rel=1e-2)
    assert down > 0.5  # genuinely large rotation


@pytest.mark.parametrize("lumped", [True, False])
def test_first_three_bending_frequencies_match_euler_bernoulli(lumped):
    n = 40
    s = cantilever(n, lumped=lumped)
    q = np.zeros(s.ndof)
    _, K, _ = s.forces(q, q, want_tangent=True)
    fr = s.free
    w2 = sla.eigh(K[np.ix_(fr, fr)], s.M[np.ix_(fr, fr)], eigvals_only=True, subset_by_index=[0, 7])
    f = np.sqrt(w2) / (2 * np.pi)
    m = SEC.mass_per_m
    analytic = [(bl ** 2) / (2 * np.pi) * np.sqrt(EI / (m * L ** 4)) for bl in (1.875104, 4.694091, 7.854757)]
    # each bending mode appears in both planes (round section); torsion and axial are far above
    for i, fa in enumerate(analytic):
        assert f[2 * i] == pytest.approx(fa, rel=1e-2)
        assert f[2 * i + 1] == pytest.approx(fa, rel=1e-2)


def test_undamped_free_vibration_conserves_energy_over_100_periods():
    n = 4
    s = cantilever(n)
    F = np.zeros(s.ndof)
    F[s.dof[n, 2]] = 0.02  # ~5 mm tip deflection: the co-rotational terms are active
    q0 = solve_static(s, F, n_load_steps=1)
    fa = 1.875104 ** 2 / (2 * np.pi) * np.sqrt(EI / (SEC.mass_per_m * L ** 4))
    T1 = 1 / fa
    opts = GenAlpha(rho_inf=1.0, h_max_s=T1 / 20, adaptive=False, newton_tol=1e-9, tangent="reuse")
    hist = integrate(s, 100 * T1, q0=q0, v0=np.zeros(s.ndof), opts=opts)
    E = np.array([0.5 * v @ s.M @ v + s.strain_energy(q) for q, v in zip(hist.q, hist.v)])
    assert np.abs(E / E[0] - 1).max() < 1e-4
    # and it really vibrated: the tip passed through the opposite side
    assert hist.q[:, s.dof[n, 2]].min() < -0.9 * q0[s.dof[n, 2]]


def test_damping_is_objective_rigid_rotation_is_not_resisted():
    sec = circular_section(3.96e-3, 134e9, 1600.0, beta_s=1e-3)
    s = cantilever(4, sec=sec)
    # rigid spin about x through the root: deformation rates vanish, so no force
    from solvers.wingfe.rotation import expm
    q = np.zeros(s.ndof)
    v = np.zeros(s.ndof)
    w = np.array([3.0, 0.0, 0.0])
    R = expm(np.array([0.3, 0.0, 0.0]))
    for i in range(5):
        X = s.X[i]
        q[s.dof[i, :3]] = R @ X - X
        q[s.dof[i, 3:]] = [0.3, 0, 0]
        v[s.dof[i, :3]] = np.cross(w, R @ X)
        v[s.dof[i, 3:]] = w
    f = s.forces(q, v)
    assert np.abs(f).max() < 1e-6
    v[s.dof[4, 2]] += 0.1  # a deformation rate is damped
    assert np.abs(s.forces(q, v)).max() > 1e-4


def test_compiled_kernels_agree_with_numpy_reference():
    import solvers.wingfe.beam as b
    sec = circular_section(3.96e-3, 134e9, 1600.0, beta_s=1e-3)
    s = cantilever(3, sec=sec)
    rng = np.random.default_rng(3)
    q = rng.normal(size=s.ndof) * 0.05
    v = rng.normal(size=s.ndof)
    if not b.USE_NUMBA:
        pytest.skip("numba not available")
    f1, K1, C1 = s.forces(q, v, want_tangent=True)
    try:
        b.USE_NUMBA = False
        f2, K2, C2 = s.forces(q, v, want_tangent=True)
    finally:
        b.USE_NUMBA = True
    assert np.allclose(f1, f2, rtol=1e-7, atol=1e-7 * np.abs(f2).max())
    assert np.allclose(C1, C2, rtol=1e-7, atol=1e-7 * np.abs(C2).max())
    assert np.allclose(K1, K2, rtol=1e-4, atol=1e-5 * np.abs(K2).max())
