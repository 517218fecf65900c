"""The compliant pivot bearing at the wing root (issue 16, session 12): the mount's vertical bounce under
the wing's reaction force, solved per harmonic from the simulated cycle (solvers.identify.effects.pivot)."""
from __future__ import annotations

import math

import numpy as np
import pytest

from solvers.identify.effects import REGISTRY, WingCycle
from solvers.identify.effects.pivot import bearing_motion


def _harmonics(y: np.ndarray, n: int) -> np.ndarray:
    """Complex Fourier coefficients 0..n-1 of one uniformly sampled period (end point excluded)."""
    return np.fft.rfft(y)[:n] / y.size


def test_bearing_motion_of_a_rod_matches_exudyn():
    """A rigid rod (m = 25 g, L = 0.4 m) driven about x on a hub (m_h = 10 g) that slides along z on a
    spring-damper (k = 1800 N/m, d = 1.5 N·s/m; resonance 38 Hz), with gravity, built in Exudyn (generalized-α,
    h = 2.5e-4 s): the hub's z over the 8th cycle against bearing_motion of the rod's first moment
    G = m (L/2)(0, cos φ, sin φ) — harmonics 0..4 within 0.2 % of the first harmonic's amplitude (measured: 1e-5; the α-method's
    period error at ω h ≤ 0.05 is ~1e-4, the start-up transient e^{−ζ ω t} has decayed by e^{−40})."""
    exu = pytest.importorskip("exudyn")
    from exudyn.itemInterface import MarkerBodyPosition, ObjectConnectorCartesianSpringDamper
    from exudyn.rigidBodyUtilities import RigidBodyInertia

    m, L, mh, k, d = 0.025, 0.4, 0.010, 1800.0, 1.5
    f, A, A2, c0 = 4.3, math.radians(27.0), math.radians(3.0), math.radians(-9.0)
    w = 2 * math.pi * f
    t_ramp = 2.0 / f

    def phi(t):
        s = min(max(t / t_ramp, 0.0), 1.0)
        r = s ** 3 * (10 - 15 * s + 6 * s * s)
        return r * (c0 - A * math.sin(w * t) + A2 * math.sin(2 * w * t + 0.4))

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    g = [0.0, 0.0, 9.81]
    ground = mbs.CreateGround(referencePosition=[0, 0, 0])
    hub = mbs.CreateRigidBody(referencePosition=[0, 0, 0], inertia=RigidBodyInertia(
        mass=mh, inertiaTensor=np.diag([1e-6, 1e-6, 1e-6])), gravity=g)
    Ic = m * L ** 2 / 12
    rod = mbs.CreateRigidBody(referencePosition=[0, L / 2, 0], inertia=RigidBodyInertia(
        mass=m, inertiaTensor=np.diag([Ic, 1e-7, Ic])), gravity=g)
    # the bearing: a slider that does not turn, free along z only; the hub turns on it by φ(t). (A generic
    # joint ground → hub with z free and the rotation offset would free the hub's *turned* z axis instead:
    # the hub then also moves along y, by −s sin φ — measured, docs/decisions.md session 12, pivot22.)
    slider = mbs.CreateRigidBody(referencePosition=[0, 0, 0], inertia=RigidBodyInertia(
        mass=1e-6, inertiaTensor=np.diag([1e-10, 1e-10, 1e-10])), gravity=g)
    mbs.CreateGenericJoint(bodyNumbers=[ground, slider], position=[0, 0, 0], constrainedAxes=[1, 1, 0, 1, 1, 1],
                           useGlobalFrame=True)
    mbs.CreateGenericJoint(bodyNumbers=[slider, hub], position=[0, 0, 0], constrainedAxes=[1] * 6, useGlobalFrame=True,
                           offsetUserFunction=lambda mbs_, t, i, p: [0, 0, 0, phi(t), 0, 0])
    mbs.CreateGenericJoint(bodyNumbers=[hub, rod], position=[0, 0, 0], constrainedAxes=[1] * 6, useGlobalFrame=True)
    mg = mbs.AddMarker(MarkerBodyPosition(bodyNumber=ground, localPosition=[0, 0, 0]))
    mk = mbs.AddMarker(MarkerBodyPosition(bodyNumber=hub, localPosition=[0, 0, 0]))
    mbs.AddObject(ObjectConnectorCartesianSpringDamper(markerNumbers=[mg, mk], stiffness=[0, 0, k],
                                                       damping=[0, 0, d]))
    sens = mbs.AddSensor(exu.itemInterface.SensorBody(bodyNumber=hub, storeInternal=True,
                                                      outputVariableType=exu.OutputVariableType.Position))
    mbs.Assemble()
    T, n_cyc, h = 1 / f, 8, 2.5e-4
    ss = exu.SimulationSettings()
    ss.timeIntegration.endTime = n_cyc * T
    ss.timeIntegration.numberOfSteps = int(round(n_cyc * T / h))
    ss.timeIntegration.generalizedAlpha.spectralRadius = 0.8
    ss.timeIntegration.verboseMode = 0
    ss.solutionSettings.writeSolutionToFile = False
    ss.solutionSettings.sensorsWritePeriod = h
    mbs.SolveDynamic(ss)
    data = mbs.GetSensorStoredData(sens)
    assert np.max(np.abs(data[:, 2])) < 1e-9               # the hub moves along z only
    K = 200
    tau = np.arange(K) / K
    t_last = (n_cyc - 1 + tau) * T
    uz = np.interp(t_last, data[:, 0], data[:, 3])
    ph = np.array([phi(t) for t in t_last])
    cyc = WingCycle(tau, m * (L / 2) * np.c_[np.zeros(K), np.cos(ph), np.sin(ph)], m, f)
    ours = bearing_motion(cyc, 1 / k, hub_mass_kg=mh, damping_ns_per_m=d)
    He, Ho = _harmonics(uz, 5), _harmonics(ours, 5)
    assert abs(He[1]) > 2e-4                     # a 0.5 mm bounce at the flapping frequency (its real size)
    print("harmonics |u_n| (mm) Exudyn", np.abs(He) * 1e3, "error", np.abs(He - Ho) * 1e3)
    assert np.max(np.abs(He - Ho)) < 0.002 * abs(He[1]), (np.abs(He), np.abs(He - Ho))
    # without the rod's own mass in the bearing's moving mass (hub only) the prediction misses: the test can fail
    bare = _harmonics(bearing_motion(WingCycle(tau, cyc.first_moment_kg_m, 0.0, f), 1 / k, mh, d), 5)
    assert np.max(np.abs(He - bare)) > 0.03 * abs(He[1]), np.abs(He - bare)


def test_pivot_bearing_effect_is_a_mount_candidate():
    e = REGISTRY["pivot_bearing"]
    assert e.dsnm is not None and e.mount_motion is not None
    assert "pivot bearing" in e.place and "mount" in e.place and "along z" in e.axis
    K = 64
    cyc = WingCycle(np.arange(K) / K, np.zeros((K, 3)), 0.02, 4.0)
    u = e.mount_motion(cyc, {"pivot_compliance_m_per_n": 1e-3, "pivot_hub_mass_kg": 0.01})
    # a wing at rest sags by (m_h + M) g c
    assert np.allclose(u[:, 2], 0.03 * 9.81 * 1e-3) and np.all(u[:, :2] == 0)
    assert np.all(e.mount_motion(cyc, {"pivot_compliance_m_per_n": 0.0}) == 0)
    with pytest.raises(ValueError, match="pivot_compliance_m_per_n"):
        bearing_motion(cyc, -1e-3)



@pytest.fixture(scope="module")
def pivot_cases():
    """A synthetic CCM benchtop (rigid spar: the CJ is the only compliance, runs are cheap) on a compliant
    pivot bearing (c = 0.5 mm/N, hub 10 g: a 0.5 mm bounce, 1.4° of measured driver), and its control."""
    from solvers.identify.cases import make_case
    from solvers.identify.diagnosis import diagnose

    cands = ["pivot_bearing", "joint_friction", "clamp_compliance", "mass_damping"]
    out = {}
    for name, conc in (("pivot", {"pivot_compliance_m_per_n": 5e-4, "pivot_hub_mass_kg": 0.01}), ("control", {})):
        case = make_case(name, conc, {"ks_nm_per_rad": 1.85}, n_cycles=6, seed=5, spar_flex=False)
        out[name] = (case, diagnose(case.recording, case.rig, candidates=cands, structural=False, spar_flex=False,
                                    cpu_budget_s=60))
    return out


def test_diagnosis_finds_the_pivot_bearing_and_its_compliance(pivot_cases):
    case, d = pivot_cases["pivot"]
    names = [f.effect for f in d.findings]
    assert names and names[0] == "pivot_bearing", d.note()
    f = d.findings[0]
    assert "pivot bearing" in f.place and "along z" in f.axis
    c = f.params["pivot_compliance_m_per_n"]["si"]
    assert c == pytest.approx(5e-4, rel=0.1), d.note()
    assert d.final_params["ks_nm_per_rad"]["si"] == pytest.approx(1.85, rel=0.05)
    assert "joint_friction" not in names


def test_diagnosis_of_the_control_reports_no_bearing(pivot_cases):
    _case, d = pivot_cases["control"]
    assert "pivot_bearing" not in [f.effect for f in d.findings], d.note()


def test_the_mount_acceleration_in_the_compiled_run_equals_the_python_load():
    """The periodic gravity the bearing puts into the run (kernel._gravity_at: g − ü ẑ) against the same
    field as a Python load term −m_i ü(t) ẑ on every link (the LSODA reference path): the markers agree to
    the integrators' tolerance (rtol 1e-7), and differ from the run without it by far more."""
    from geometry.wing import layout_from_rig
    from solvers.identify.cases import TRUTH_SIM, benchtop_rig
    from solvers.identify.effects.pivot import base_gravity
    from solvers.identify.model import setup_for
    from solvers.identify.synthetic import default_driver

    layout = layout_from_rig(benchtop_rig().to_dict())
    drv = default_driver(4.3)
    v = {"pivot_compliance_m_per_n": 5e-4, "pivot_hub_mass_kg": 0.01}
    tau = np.arange(100) / 100
    labels = ("S330", "S500")
    sim = {**TRUTH_SIM, "rtol": 1e-7, "atol": 1e-10, "steady_tol_m": 1e-7}
    st = setup_for(layout, drv, {}, [], spar_flex=False)     # the first pass's field (the rigid wing's ü)
    st.add_edit(lambda model: setattr(model, "grav", base_gravity(model, drv, v["pivot_compliance_m_per_n"],
                                                                   v["pivot_hub_mass_kg"])))
    ours = st.simulate(tau, labels, **sim)

    class Load:
        def __init__(self, model):
            g = base_gravity(model, drv, v["pivot_compliance_m_per_n"], v["pivot_hub_mass_kg"])
            self.m, self.w, self.c = model.mass.copy(), g[3], g[4:].reshape(-1, 6)

        def __call__(self, t, r, A, vel, w, q, qd):
            n = np.arange(1, len(self.c) + 1)
            gz = float(np.sum(self.c[:, 2] * np.cos(n * self.w * t) + self.c[:, 5] * np.sin(n * self.w * t)))
            F = np.zeros((self.m.size, 3))
            F[:, 2] = self.m * gz
            return F, np.zeros((self.m.size, 3))

    ref = setup_for(layout, drv, {}, [], spar_flex=False)
    ref.add_term(Load)
    theirs = ref.simulate(tau, labels, **{**sim, "method": "LSODA"})
    plain = setup_for(layout, drv, {}, [], spar_flex=False).simulate(tau, labels, **sim)
    print("compiled vs python load (m)", np.max(np.abs(ours - theirs)), "bearing load changes (m)", np.max(np.abs(ours - plain)))
    assert np.max(np.abs(ours - theirs)) < 2e-5, np.max(np.abs(ours - theirs))
    assert np.max(np.abs(ours - plain)) > 2e-4
