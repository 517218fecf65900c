"""Physics checks of the native CCM FE solver (solvers.fe.solver).

Analytic: pure end moment on a prismatic bar, ML/EI at small load and the
elastica (a circular arc, rotation still ML/EI) at large load. Contact: a
notch hinge whose slot closes under negative bending gives a bilinear
moment-angle curve with the kink where the slot width over the lever arm says.
"""
import math

import numpy as np
import pytest

from solvers.fe.cj import fit_bilinear
from solvers.fe.material import LinearElastic, delrin
from solvers.fe.solver import FESolver, LoadCase, standard_cases
from tests.fe_meshes import bar_mesh, hinge_mesh

E, NU = 1.4e9, 0.3
L, B, H = 0.05, 0.004, 0.004
EI = E * B * H ** 3 / 12


@pytest.fixture(scope="module")
def bar():
    return bar_mesh(L, B, H, 0.002)


def test_small_moment_rotation_is_ML_over_EI(bar):
    M = 0.005
    r = FESolver(bar, LinearElastic(E, NU)).run([LoadCase("b", (M, 0, 0), n_steps=1)])
    c = r.cases["b"]
    assert c.converged
    expected = M * L / EI
    assert c.tip_rad[0] == pytest.approx(expected, rel=0.02)
    assert abs(c.tip_rad[1]) < 1e-3 * expected and abs(c.tip_rad[2]) < 1e-3 * expected
    # and the moment about z bends the other way, same stiffness (square section)
    r2 = FESolver(bar, LinearElastic(E, NU)).run([LoadCase("s", (0, 0, -M), n_steps=1)])
    assert r2.cases["s"].tip_rad[2] == pytest.approx(-expected, rel=0.02)


def test_elastica_large_rotation_is_still_ML_over_EI(bar):
    """Pure moment bends the bar into a circular arc: rotation ML/EI exactly (to 3 %) at 60°."""
    target = math.radians(60)
    M = EI * target / L
    r = FESolver(bar, LinearElastic(E, NU)).run([LoadCase("b", (M, 0, 0), n_steps=4)])
    c = r.cases["b"]
    assert c.converged, c.status
    assert c.tip_rad[0] == pytest.approx(target, rel=0.03)
    assert math.degrees(c.tip_rad[0]) >= 45
    # circular arc: tip displacement of the centroid follows R(1-cos), R sin
    Rc = L / c.tip_rad[0]
    s = FESolver(bar, LinearElastic(E, NU))
    tipn = s.tip_nodes
    u_tip = c.displacement_m[tipn].mean(axis=0)
    assert u_tip[1] == pytest.approx(Rc * math.sin(c.tip_rad[0]) - L, rel=0.05)
    assert abs(u_tip[2]) == pytest.approx(Rc * (1 - math.cos(c.tip_rad[0])), rel=0.05)
    # curve is linear in the moment (geometrically exact pure bending)
    curve = c.curve
    assert np.allclose(curve[:, 1], curve[:, 0] * L / EI, rtol=0.03, atol=1e-6)


def test_mass_and_inertia_of_the_bar(bar):
    s = FESolver(bar, delrin())
    m = 1420 * L * B * H
    assert s.mass_kg == pytest.approx(m, rel=1e-9)
    assert s.inertia_kg_m2[0, 0] == pytest.approx(m * (L ** 2 + H ** 2) / 12, rel=1e-6)
    assert s.inertia_kg_m2[1, 1] == pytest.approx(m * (B ** 2 + H ** 2) / 12, rel=1e-6)


def test_delrin_uniaxial_curve_is_reproduced():
    """A homogeneous uniaxial stress state follows the App. C curve at its points."""
    from scipy.optimize import brentq
    mat = delrin()
    for eps, sig in ((0.01, 14e6), (0.04, 31e6), (0.10, 41e6)):
        def lateral_stress(e_lat):
            Eg = np.diag([eps, e_lat, e_lat])[None]
            S, _ = mat.stress_tangent(Eg)
            return S[0, 1]
        e_lat = brentq(lateral_stress, -eps, 0.0)
        S, _ = mat.stress_tangent(np.diag([eps, e_lat, e_lat])[None])
        assert S[0, 0] == pytest.approx(sig, rel=2e-3)


def test_material_tangent_matches_finite_differences():
    mat = delrin()
    rng = np.random.default_rng(1)
    A = rng.normal(size=(3, 3)) * 0.02
    Eg = 0.5 * (A + A.T)
    S, D = mat.stress_tangent(Eg[None])
    h = 1e-7
    idx = [(0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1)]
    for col, (i, j) in enumerate(idx):
        dE = np.zeros((3, 3))
        if i == j:
            dE[i, i] = h
        else:
            dE[i, j] = dE[j, i] = h / 2          # engineering shear increment h
        Sp, _ = mat.stress_tangent((Eg + dE)[None])
        Sm, _ = mat.stress_tangent((Eg - dE)[None])
        assert np.allclose((Sp - Sm)[0] / (2 * h), D[0][:, col], rtol=1e-5, atol=1e-3 * mat.E_pa * 1e-3)


def test_compiled_assembly_equals_numpy_reference_and_tangent_is_the_force_derivative(bar):
    """The numba element loops give the vectorised reference's f and K, and K is df/du."""
    s = FESolver(bar, delrin())
    rng = np.random.default_rng(3)
    u = rng.normal(size=(s.nn, 3)) * 2e-5 + np.column_stack([0 * s.X[:, 0], 0.02 * s.X[:, 2] ** 2, 0 * s.X[:, 0]])
    f, K = s._internal(u)
    f0, K0 = s._internal_numpy(u)
    assert np.allclose(f, f0, rtol=1e-10, atol=1e-12 * np.abs(f0).max())
    assert abs(K - K0).max() <= 1e-10 * abs(K0).max()
    fn, Kn = s._internal(u, want_K=False)
    assert Kn is None and np.allclose(fn, f, rtol=0, atol=1e-13 * np.abs(f).max())
    du = rng.normal(size=u.shape) * 1e-9
    fp, _ = s._internal(u + du, want_K=False)
    fm, _ = s._internal(u - du, want_K=False)
    fd = (fp - fm) / 2
    assert np.linalg.norm(K @ du.ravel() - fd) <= 1e-5 * np.linalg.norm(fd)


@pytest.fixture(scope="module")
def hinge_response():
    m = hinge_mesh(size_m=0.002)
    s = FESolver(m, LinearElastic(E, NU))
    return m, s.run([LoadCase("neg", (-0.3, 0, 0), n_steps=6), LoadCase("pos", (0.3, 0, 0), n_steps=3)])


def test_contact_makes_the_curve_bilinear_with_the_kink_at_gap_over_lever_arm(hinge_response):
    m, r = hinge_response
    neg, pos = r.cases["neg"], r.cases["pos"]
    assert neg.converged and pos.converged, (neg.status, pos.status)
    assert neg.contact_nodes > 0 and pos.contact_nodes == 0
    phi = np.concatenate([neg.curve[1:, 1], pos.curve[1:, 1]])
    mom = np.concatenate([neg.curve[1:, 0], pos.curve[1:, 0]])
    fit = fit_bilinear(phi, mom)
    assert fit.r2 > 0.99
    assert fit.phi_sc_rad < 0
    assert 1 + fit.ka_rel > 2.0                        # post/pre-contact stiffness ratio
    # slot 0.75 mm wide, closing at the top face (z = -4 mm) about the ligament centre
    # (z = +3.25 mm): lever arm 7.25 mm -> 5.9 deg of relative rotation, plus the bulk's share
    lever = 0.008 / 2 + 0.008 / 2 - 0.0015 / 2
    kink = 0.00075 / lever
    assert -fit.phi_sc_rad == pytest.approx(kink, rel=0.2)
    # only the contact side is stiff: the flexible side is linear in the moment
    assert np.allclose(pos.curve[:, 1] / pos.curve[-1, 1], pos.curve[:, 0] / pos.curve[-1, 0], atol=0.02)


def test_stress_field_and_peak_von_mises(hinge_response):
    m, r = hinge_response
    c = r.cases["pos"]
    assert c.element_von_mises_pa.shape == (len(m.tets),)
    assert c.nodal_von_mises_pa.shape == (len(m.points_m),)
    assert c.peak_von_mises_pa == pytest.approx(c.element_von_mises_pa.max())
    # beam estimate in the ligament: sigma = 6M/(b t^2), the peak stands at or above it
    sig = 6 * 0.3 / (0.006 * 0.0015 ** 2)
    assert 0.7 * sig < c.peak_von_mises_pa < 3 * sig


def test_non_converging_step_keeps_last_state_and_reports(bar, monkeypatch):
    s = FESolver(bar, LinearElastic(E, NU))
    orig = s._newton
    calls = {"n": 0}

    def flaky(q, M, ref):
        calls["n"] += 1
        if calls["n"] > 2:          # the third and later increments never converge
            q2, its, res, ok, nc = orig(q, M, ref)
            return q2 * 0 + np.nan, its, np.inf, False, nc
        return orig(q, M, ref)
    monkeypatch.setattr(s, "_newton", flaky)
    c = s.run_case(LoadCase("b", (0.01, 0, 0), n_steps=4))
    assert not c.converged
    assert "did not converge" in c.status and "50.0%" in c.status
    assert np.all(np.isfinite(c.tip_rad))
    assert c.tip_rad[0] == pytest.approx(0.005 * L / EI, rel=0.02)   # the state at 50 % load
    assert len(c.curve) == 3 and any(not st.converged for st in c.steps)


def test_bad_inputs_are_refused(bar):
    with pytest.raises(ValueError, match="moment_nm"):
        LoadCase("x", (float("nan"), 0, 0))
    with pytest.raises(ValueError, match="zero"):
        LoadCase("x", (0, 0, 0))
    with pytest.raises(ValueError, match="which"):
        standard_cases(which="sideways")
    assert [c.name for c in standard_cases()] == ["upstroke", "downstroke"]
    up, down = standard_cases()
    assert up.moment_nm[0] > 0 > down.moment_nm[0] and up.preload_nm[2] == down.preload_nm[2] > 0


def test_reduced_tangent_equals_the_sparse_triple_product(bar):
    """PᵀKP by the index maps equals the explicit product (rotated tip, nonzero moment)."""
    import scipy.sparse as sp
    from solvers.fe.solver import _rot_derivs
    s = FESolver(bar, delrin())
    rng = np.random.default_rng(5)
    q = rng.normal(size=s.ndof) * 1e-7
    q[s.nfree + 3:] = (0.02, -0.01, 0.015)
    r, Kr, _ = s._system(q, np.array([0.1, 0.0, 0.05]))
    f, K = s._internal(s._full_u(q))
    th = q[s.nfree + 3:]
    dR, d2R = _rot_derivs(th)
    P = s._P(th, dR)
    ref = (P.T @ (K @ P)).tocsr()
    Gth = np.einsum("ni,jkil,nl->jk", f.reshape(-1, 3)[s.tip_nodes], d2R, s.dtip)
    ref = ref + sp.csr_matrix((Gth.ravel(), (np.repeat(s.nfree + 3 + np.arange(3), 3),
                                             np.tile(s.nfree + 3 + np.arange(3), 3))), shape=ref.shape)
    assert abs(Kr - ref).max() <= 1e-10 * abs(ref).max()
    assert np.allclose(Kr.toarray()[s.nfree:, s.nfree:], ref.toarray()[s.nfree:, s.nfree:], rtol=1e-9, atol=1e-9)


def test_ramp_stops_at_the_stress_limit_as_the_cj_cases_do(bar):
    """§3.6.2: the CJ ramps run "until the yield stress of the material was reached". The state
    that would pass the limit is discarded, so every reported state is at or below it; the beam
    stress 6M/(BH²) bounds the peak von Mises from below, so the ramp stops at or before the
    moment at which the beam stress alone reaches the limit."""
    limit = 20e6
    m_beam = limit * B * H ** 2 / 6            # moment at which the beam stress is the limit
    cap = 2.5 * m_beam
    case = LoadCase("b", (cap, 0, 0), n_steps=10, stop_von_mises_pa=limit)
    c = FESolver(bar, LinearElastic(E, NU)).run([case]).cases["b"]
    assert c.stopped_at_limit and c.converged, c.status
    vm = c.curve_von_mises_pa
    assert vm.shape == (len(c.curve),) and vm[0] == 0.0
    assert vm[-1] <= limit and vm[-1] == pytest.approx(c.peak_von_mises_pa, rel=1e-9)
    assert np.all(np.diff(vm) > 0)                # monotone loading, monotone stress
    m_last = c.curve[-1, 0]
    assert m_last <= m_beam
    # the next increment would have passed it: within one increment of where the peak reaches it
    assert vm[-1] * (m_last + cap / 10) / m_last > limit
    assert c.steps[-1].note == "past the stress limit: discarded"
    assert np.allclose(c.tip_rad, c.curve[-1, 1:])   # the kept state is the reported one
    with pytest.raises(ValueError, match="stop_von_mises_pa"):
        LoadCase("b", (cap, 0, 0), stop_von_mises_pa=-1.0)
    from solvers.fe.calculix import run_calculix
    with pytest.raises(ValueError, match="not supported by the CalculiX backend"):
        run_calculix(bar, [case])                     # it parses no stresses: refused, not ignored


def test_contact_force_is_the_energy_gradient_and_the_tangent_its_derivative():
    """Penetrated slave nodes of the notch hinge: the penalty force is −∂E/∂x of the contact
    energy (central differences), and the tangent with the curvature term is ∂f/∂x (so Newton
    can converge quadratically once the contact set is settled)."""
    m = hinge_mesh(size_m=0.002)
    c = FESolver(m, LinearElastic(E, NU)).contact
    rng = np.random.default_rng(7)
    # slave nodes moved off the master's edges (the faceted master is only C0 across them:
    # the slave and master faces are meshed alike, so slave nodes project onto master edges)
    x = m.points_m.copy()
    x[c.slave] += rng.normal(size=(len(c.slave), 3)) * 2e-5
    c.evaluate(x)
    g, _, tri, inside = c.last_pairing
    n = c._cur_normals[tri]
    sel = inside
    # push the slave nodes through the master plane by 1–3 µm, move everything by 0.1 µm at random
    x[c.slave[sel]] -= (g[sel] + rng.uniform(1e-6, 3e-6, sel.sum()))[:, None] * n[sel]
    x += rng.normal(size=x.shape) * 1e-7
    c.curvature = True
    fi, fv, rr, cc, kv, st = c.evaluate(x)
    assert st.n_active >= 10
    f = np.bincount(fi, fv, minlength=x.size)
    K = np.zeros((x.size, x.size))
    np.add.at(K, (rr, cc), kv)
    v = rng.normal(size=x.shape) * 1e-8
    ep = c.evaluate(x + v)[5].energy_j
    em = c.evaluate(x - v)[5].energy_j
    assert (ep - em) / 2 == pytest.approx(f @ v.ravel(), rel=1e-5)
    fp = np.bincount(*c.evaluate(x + v)[:2], minlength=x.size)
    fm = np.bincount(*c.evaluate(x - v)[:2], minlength=x.size)
    fd = (fp - fm) / 2
    assert np.linalg.norm(K @ v.ravel() - fd) <= 1e-5 * np.linalg.norm(fd)


def _uniaxial_strain_nominal_stress(mat, lam):
    """λ·S11 (Pa) under homogeneous uniaxial strain F = diag(λ, 1, 1)."""
    Eg = np.zeros((len(lam), 3, 3))
    Eg[:, 0, 0] = (lam ** 2 - 1) / 2
    S, _ = mat.stress_tangent(Eg)
    return lam * S[:, 0]


def test_delrin_law_stays_stable_in_compression_and_is_unchanged_above_the_barrier():
    """Uniaxial strain: the nominal stress must rise with the stretch (Drucker stability) down to
    λ = 0.2 and go to −∞ as the volume vanishes. The bulk term K·tr(E) alone has its minimum
    at λ ≈ 0.59 (the Green–Lagrange measure does not see volume loss); the volume barrier below
    J = 0.9 must remove it and leave every state with J ≥ 0.9 exactly as before."""
    mat = delrin()
    plain = type(mat)(mat.E_pa, mat.nu, mat.curve, j_barrier=0.0)
    lam = np.linspace(0.2, 1.0, 161)
    P0 = _uniaxial_strain_nominal_stress(plain, lam)
    assert not np.all(np.diff(P0) > 0)                      # the unbarriered law turns round
    P = _uniaxial_strain_nominal_stress(mat, lam)
    assert np.all(np.diff(P) > 0)
    assert _uniaxial_strain_nominal_stress(mat, np.array([0.05]))[0] < -10 * mat.K
    rng = np.random.default_rng(3)
    A = rng.normal(size=(400, 3, 3)) * 0.03
    Eg = 0.5 * (A + A.transpose(0, 2, 1))
    J = np.sqrt(np.linalg.det(2 * Eg + np.eye(3)))
    keep = J >= 0.9
    assert keep.sum() > 300
    S, D = mat.stress_tangent(Eg[keep])
    S0, D0 = plain.stress_tangent(Eg[keep])
    assert np.array_equal(S, S0) and np.array_equal(D, D0)


def test_material_tangent_matches_finite_differences_inside_the_volume_barrier():
    mat = delrin()
    Eg = np.diag([-0.2, 0.01, 0.02]) + 0.01
    assert np.sqrt(np.linalg.det(2 * Eg + np.eye(3))) < 0.85      # the barrier acts here
    S, D = mat.stress_tangent(Eg[None])
    h = 1e-7
    for col, (i, j) in enumerate([(0, 0), (1, 1), (2, 2), (1, 2), (0, 2), (0, 1)]):
        dE = np.zeros((3, 3))
        if i == j:
            dE[i, i] = h
        else:
            dE[i, j] = dE[j, i] = h / 2
        Sp, _ = mat.stress_tangent((Eg + dE)[None])
        Sm, _ = mat.stress_tangent((Eg - dE)[None])
        assert np.allclose((Sp - Sm)[0] / (2 * h), D[0][:, col], rtol=1e-6, atol=1e-6 * np.abs(D[0]).max())


def test_woodbury_preconditioner_inverts_the_contact_updated_tangent(bar):
    """(F + U C Uᵀ)⁻¹ by the Woodbury identity (the contact terms of the low-rank path, session 9)
    is the exact inverse of the updated matrix, and a pair's cached F⁻¹u is reused only while its u
    moved by less than the reuse tolerance (the preconditioner is then exact for the cached u)."""
    import scipy.sparse.linalg as spla
    from solvers.fe.solver import _LowRank
    s = FESolver(bar, LinearElastic(E, NU))
    _, K, _ = s._system(np.zeros(s.ndof), np.zeros(3))
    lu = spla.splu(K.tocsc())
    solved = [0]

    def fac(b):
        solved[0] += 1 if b.ndim == 1 else b.shape[1]
        return lu.solve(b)
    rng = np.random.default_rng(3)
    m = 4
    U = np.zeros((s.ndof, m))
    for j in range(m):                           # 12-DOF-like sparse columns, as Pᵀ∂g
        U[rng.choice(s.nfree, 12, replace=False), j] = rng.normal(size=12)
    # penalty stiffnesses at the model's scale (k_N = 10·E·A/h is of the order of diag K). Woodbury's
    # cancellation error grows with c/λmin(F) (the slender bar's bending modes make λmin small): the
    # residual is ~1e-6 here, 5e-5 at 100× diag K, enough for a preconditioner (GMRES accepts on the
    # true residual); a wrong update or a stale column leaves an O(1e-2..1) residual
    c = K.diagonal().max() * np.array([1.0, 0.1, 0.01, 10.0])
    keys = np.arange(m) * 7 + 1
    lr = _LowRank(fac, 1e-2)
    prec = lr.preconditioner(keys, U, c)
    assert solved[0] == m
    b = rng.normal(size=s.ndof) * np.abs(K.diagonal())
    Kt = lambda v, W: K @ v + W @ (c * (W.T @ v))          # noqa: E731
    res = lambda p, W: np.linalg.norm(Kt(p(b), W) - b) / np.linalg.norm(b)   # noqa: E731
    assert res(prec, U) <= 1e-4
    # a 0.1 % move of every column: all reused (only the one solve of the apply below)
    U2 = U * (1 + 1e-3 * rng.normal(size=U.shape))
    solved[0] = 0
    prec2 = lr.preconditioner(keys, U2, c)
    assert solved[0] == 0
    assert res(prec2, U) <= 1e-4
    # a 5 % move of one column: that one is solved again and used as it is now
    U3 = U.copy()
    U3[:, 2] = U[:, 2] + 0.05 * np.linalg.norm(U[:, 2]) * np.eye(s.ndof)[:, 5]
    solved[0] = 0
    prec3 = lr.preconditioner(keys, U3, c)
    assert solved[0] == 1
    assert res(prec3, U3) <= 1e-4
    assert res(prec3, U) > 1e-2


def test_low_rank_contact_path_reproduces_the_refactorising_one(hinge_response):
    """The notch hinge closing its slot: contact by a Woodbury update of the contact-free factor
    gives the tip rotation of the path that refactorises the tangent with the contact terms
    (the same Newton iterates to the linear tolerance), with fewer factorisations."""
    m, r = hinge_response
    case = LoadCase("neg", (-0.3, 0, 0), n_steps=6)
    out = {}
    for low in (True, False):
        s = FESolver(m, LinearElastic(E, NU))
        s.lowrank_contact = low
        c = s.run_case(case)
        assert c.converged and c.contact_nodes > 0, c.status
        out[low] = (c.tip_rad, s.n_factor, sum(st.iterations for st in c.steps))
    # both converge to the Newton tolerance (1e-6 of the reference force): equal to ~1e-6 of |tip|
    tip = np.linalg.norm(out[False][0])
    assert np.linalg.norm(out[True][0] - out[False][0]) <= 1e-5 * tip
    assert out[True][2] == out[False][2]
    assert out[True][1] < out[False][1]
    assert np.linalg.norm(out[True][0] - r.cases["neg"].tip_rad) <= 1e-5 * tip


def test_contact_pairing_keeps_its_master_triangle_within_the_margin():
    """Pairing hysteresis: a slave node moved by a small fraction of the face size keeps the
    master triangle it met (where the memoryless pairing flips at facet edges), and one moved
    far takes the best triangle again."""
    m = hinge_mesh(size_m=0.002)
    c = FESolver(m, LinearElastic(E, NU)).contact
    rng = np.random.default_rng(11)
    x = m.points_m.copy()
    x[c.slave] += rng.normal(size=(len(c.slave), 3)) * 2e-5
    c.reset_pairing()
    c.evaluate(x)
    tri0 = c.last_pairing[2].copy()
    ok0 = c.last_pairing[3].copy()
    mem = c.pair_memory.copy()
    x1 = x.copy()
    x1[c.slave] += rng.normal(size=(len(c.slave), 3)) * 1e-5            # 0.005 of h = 2 mm
    c.pair_memory = None                                                # memoryless
    c.evaluate(x1)
    tri_free = c.last_pairing[2].copy()
    flipped = ok0 & (tri_free != tri0)
    assert flipped.sum() >= 3                                           # the premise: flips exist
    c.pair_memory = mem.copy()
    c.evaluate(x1)
    assert np.array_equal(c.last_pairing[2][flipped], tri0[flipped])
    # moved by half a face size along the gap: the remembered triangle is left for the best one
    t = np.cross(c._cur_normals[tri0[0]], [1.0, 0, 0])
    t /= np.linalg.norm(t)
    x2 = x.copy()
    x2[c.slave] += 1e-3 * t
    c.pair_memory = None
    c.evaluate(x2)
    best = c.last_pairing[2].copy()
    c.pair_memory = mem.copy()
    c.evaluate(x2)
    ok = c.last_pairing[3]
    assert (c.last_pairing[2][ok] != tri0[ok]).mean() > 0.5
    assert np.array_equal(c.last_pairing[2][ok], best[ok])


def test_flexible_gmres_reaches_the_true_residual_applying_the_factor_once_an_iteration(bar):
    """`FESolver._gmres` (flexible GMRES, session 10) preconditioned by a stale factor (the undeformed
    tangent, for the tangent at 0.033 rad of bending) solves K x = r to ‖Kx − r‖ ≤ rtol·‖r‖, applies the
    factor exactly once per counted iteration (scipy's gmres applied it k + 2 times), needs more
    iterations for a tighter tolerance, and returns None when the restart cycle is too short for the
    tolerance; with the exact factor one iteration suffices."""
    import scipy.sparse.linalg as spla
    s = FESolver(bar, LinearElastic(E, NU))
    _, K0, _ = s._system(np.zeros(s.ndof), np.zeros(3))
    lu0 = spla.splu(K0.tocsc())
    dq = lu0.solve(np.r_[np.zeros(s.nfree + 3), 0.02, 0.0, 0.0])          # a linear step of 0.02 N·m
    _, K, _ = s._system(dq, np.zeros(3))
    r = np.random.default_rng(5).normal(size=s.ndof) * np.abs(K.diagonal())
    for lu, its_max in ((spla.splu(K.tocsc()), 1), (lu0, 40)):
        applied = [0]

        def fac(b, lu=lu):
            applied[0] += 1
            return lu.solve(b)
        prev = 0
        for rtol in (1e-3, 1e-9):
            applied[0] = 0
            x, its = s._gmres(K, r, rtol, fac, drop=False, with_count=True)
            assert x is not None and np.linalg.norm(K @ x - r) <= rtol * np.linalg.norm(r)
            assert applied[0] == its <= its_max
            assert its >= prev
            prev = its
    assert prev > 3                  # the stale factor's 1e-9 solve took several iterations (14 measured)
    s.gmres_restart = 2
    x, its = s._gmres(K, r, 1e-9, fac, drop=False, with_count=True)
    assert x is None and its == 2
