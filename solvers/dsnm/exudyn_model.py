"""The same DSNM model built in Exudyn (independent engine for tests and benchmarks).

Optional: needs the ``exudyn`` package (test extra). Two builders:

* planar (:func:`simulate_exudyn` on a benchtop model with uncoupled joints and
  gravity in the y–z plane): every spring joint is a revolute joint about the
  link x axis with the bilinear torque of eq. 3.26 and the damping of eq. 3.29
  on φ;
* spatial (:func:`simulate_exudyn` with ``spatial=True``, and any full wing
  such as Configuration 1): every spring joint (CJ or 3R) is a spherical
  joint plus a rigid-body spring-damper connector whose user function applies
  the coupled, bilinear law of eq. 3.26–3.29 on the projected joint angles of
  eq. 3.25 (computed from Exudyn's relative rotation); the DS root is a
  spherical joint; the collar (eq. 3.6–3.7: DS tip link z kept normal to two
  LES-link vectors, the interface point in the DS link's x = 0 and z = 0
  planes) is a generic joint that leaves only the rotation about the DS link
  z axis and the sliding along the DS link y axis free.

In both, links are Exudyn rigid bodies with Euler parameters, the driver is a
generic joint with a prescribed rotation offset, and Exudyn's implicit
generalized-α integrator (fixed step) solves the index-3 DAE — no Baumgarte
terms, no Schur complement, none of this package's kernel.
"""
from __future__ import annotations

import math

import numpy as np

from .model import Model
from .trajectory import rotation_matrices

__all__ = ["simulate_exudyn"]


def _angles_jac(R):
    """Eq. 3.25 angles q = (φ, θ, ψ) of a relative rotation R and Q = ∂q/∂δ (same law as the kernel)."""
    fx, fy, fz = R[0][0], R[1][0], R[2][0]
    gx, gy, gz = R[0][1], R[1][1], R[2][1]
    q = (math.atan2(gz, gy), math.atan2(-fz, fx), math.atan2(-gx, gy))
    d1 = gy * gy + gz * gz
    d2 = fx * fx + fz * fz
    d3 = gx * gx + gy * gy
    Q = ((1.0, -gx * gy / d1, -gx * gz / d1),
         (-fx * fy / d2, 1.0, -fy * fz / d2),
         (-gx * gz / d3, -gy * gz / d3, 1.0))
    return q, Q


def _rot_xyz(a):
    """Exudyn's Tait-Bryan parameters (A = Ax·Ay·Az) → rotation matrix (rows)."""
    c0, s0, c1, s1, c2, s2 = math.cos(a[0]), math.sin(a[0]), math.cos(a[1]), math.sin(a[1]), math.cos(a[2]), math.sin(a[2])
    return ((c1 * c2, -c1 * s2, s1),
            (s0 * s1 * c2 + c0 * s2, -s0 * s1 * s2 + c0 * c2, -s0 * c1),
            (-c0 * s1 * c2 + s0 * s2, c0 * s1 * s2 + s0 * c2, c0 * c1))


def _spring_law(K, KaK, phisc, qsc, beta):
    """User function of a rigid-body spring-damper: the resistive torque Qᵀ T_q (joint-0 frame) of
    eq. 3.26–3.29; Exudyn applies it with the connector's sign (restoring on the outer link)."""
    K = [[float(x) for x in row] for row in K]
    Ka = [[float(x) for x in row] for row in KaK]
    qsc = [float(x) for x in qsc]
    phisc = float(phisc)
    beta = float(beta)

    def uf(mbs_, t, itemNumber, displacement, rotation, velocity, angularVelocity, stiffness, damping, rotJ0,
           rotJ1, offset):
        q, Q = _angles_jac(_rot_xyz(rotation))
        w = angularVelocity
        qd = [Q[a][0] * w[0] + Q[a][1] * w[1] + Q[a][2] * w[2] for a in range(3)]
        on = phisc != 0.0 and q[0] / phisc - 1.0 > 0.0
        Tq = [0.0, 0.0, 0.0]
        for a in range(3):
            acc = 0.0
            dmp = 0.0
            for b in range(3):
                kab = K[a][b]
                acc += kab * q[b]
                if on:
                    acc += Ka[a][b] * (q[b] - qsc[b])
                    kab += Ka[a][b]
                dmp += abs(kab) * qd[b]
            Tq[a] = acc + beta * dmp
        return [0.0, 0.0, 0.0] + [Q[0][k] * Tq[0] + Q[1][k] * Tq[1] + Q[2][k] * Tq[2] for k in range(3)]

    return uf


def simulate_exudyn(model: Model, t_end: float, step: float = 2e-4, stations_m=(), spectral_radius: float = 1.0,
                    driver=None, spatial: bool | None = None, modified_newton: bool = False,
                    native: bool = False):
    """Integrate ``model`` in Exudyn to ``t_end`` (s) with a fixed ``step`` (s).

    Returns (t (nt,), points (nt, n, 3)) for spar-axis points at ``stations_m`` (m from the
    wing root, LES). spatial: None = planar revolute springs for benchtop models, the spatial
    builder (spherical joints + 3D spring law, collar) otherwise; True forces the spatial one.
    modified_newton: reuse Exudyn's Jacobian across steps. native (planar builder, the model's own
    sinusoid driver): Exudyn at its best — linear spring joints (3R: no contact) as C++ torsional
    spring-dampers with constant stiffness and damping, the bilinear CJ law and the driver offset as
    Exudyn symbolic user functions (evaluated in C++, no Python call per step); the same law as the
    Python user functions. Raises ValueError for models these builders cannot represent.
    """
    lay = model.layout
    if spatial is None:
        spatial = lay.kind != "benchtop"
    if model.terms or model.compiled_terms:
        raise ValueError("the Exudyn builder does not carry registered load terms")
    drv = model.driver if driver is None else driver
    if abs(float(drv(0.0)[0])) > 1e-12:
        raise ValueError("simulate_exudyn expects the driver at 0 at t = 0 (phase A)")
    if not spatial and not model.body_clamped:
        raise ValueError("a free body (symmetric flight) needs the spatial builder (spatial=True)")
    if not spatial:
        if lay.kind != "benchtop":
            raise ValueError("simulate_exudyn builds LES-only (benchtop) models")
        K = model.sK
        if np.any(np.abs(K - np.einsum("sii->si", K)[:, :, None] * np.eye(3)) > 0) or \
                np.any(np.abs(model.sKa[:, 1:, :]) > 0) or np.any(np.abs(model.sKa[:, :, 1:]) > 0):
            raise ValueError("simulate_exudyn needs uncoupled joints (planar bending)")
        if model.grav.size != 3:
            raise ValueError("simulate_exudyn needs constant gravity (a model without a periodic gravity part)")
        if abs(model.grav[0]) > 0:
            raise ValueError("simulate_exudyn needs gravity in the y-z plane")
    import exudyn as exu

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    ground = mbs.CreateGround(referencePosition=[0, 0, 0])
    bodies, r0, A0 = _bodies(exu, mbs, model)
    # the wing's base: ground for a clamped body; for a free body (§3.3.1 symmetric flight, link 0) the body,
    # held to the inertial x–z plane with its pitch free: no y translation, no roll, no yaw
    base = ground
    if not model.body_clamped:
        base = bodies[0]
        mbs.CreateGenericJoint(bodyNumbers=[ground, base], position=list(r0[0]), rotationMatrixAxes=np.eye(3),
                               constrainedAxes=[0, 1, 0, 1, 0, 1], useGlobalFrame=True)

    def offset(mbs_, t, itemNumber, pars):
        return [0, 0, 0, float(drv(t)[0]), 0, 0]

    sym = None
    if native:
        from geometry.wing import Driver
        if spatial or driver is not None or not isinstance(model.driver, Driver):
            raise ValueError("native=True needs the planar builder and the layout's sinusoid driver")
        sym = exu.symbolic
        d = model.driver
        w, ph, A, c = 2 * math.pi * d.frequency_hz, d.phase0_rad, d.amplitude_rad, d.center_rad

        def offset(mbs_, t, itemNumber, pars):  # noqa: F811 - the same sinusoid, symbolic
            return [0, 0, 0, c - A * sym.sin(w * t + ph), 0, 0]

    # driver (eq. 3.6 FRRD): the root link clamped to the body but for the prescribed rotation about x
    mbs.CreateGenericJoint(bodyNumbers=[base, bodies[model.root_link]], position=list(model.wing_root),
                           rotationMatrixAxes=np.eye(3), constrainedAxes=[1, 1, 1, 1, 1, 1], useGlobalFrame=True,
                           offsetUserFunction=_symbolic(mbs, offset, "offsetUserFunction", "ObjectJointGeneric")
                           if native else offset)
    if spatial:
        _spatial_joints(exu, mbs, base, bodies, r0, A0, model)
    else:
        _planar_joints(mbs, bodies, r0, A0, model, sym)
    sensors = [mbs.AddSensor(exu.itemInterface.SensorBody(
        bodyNumber=bodies[k], localPosition=list(model.station_offset(k, "les", st)), storeInternal=True,
        outputVariableType=exu.OutputVariableType.Position))
        for st in stations_m for k in (model.link_at("les", st),)]
    mbs.Assemble()
    ss = exu.SimulationSettings()
    ss.timeIntegration.numberOfSteps = int(round(t_end / step))
    ss.timeIntegration.endTime = t_end
    ss.timeIntegration.generalizedAlpha.spectralRadius = spectral_radius
    ss.timeIntegration.newton.useModifiedNewton = bool(modified_newton)
    ss.timeIntegration.verboseMode = 0
    ss.solutionSettings.writeSolutionToFile = False
    ss.solutionSettings.sensorsWritePeriod = step
    ss.displayComputationTime = False
    ss.displayStatistics = False
    ss.linearSolverType = exu.LinearSolverType.EigenDense
    mbs.SolveDynamic(ss)
    data = [mbs.GetSensorStoredData(s) for s in sensors]
    t = data[0][:, 0] if data else np.zeros(0)
    pts = np.stack([d[:, 1:4] for d in data], axis=1) if data else np.zeros((0, 0, 3))
    return t, pts


def _symbolic(mbs, fn, name: str, item_type: str):
    """An Exudyn symbolic user function (expression tree evaluated in C++) recorded from ``fn``; kept
    alive in ``mbs.variables`` for the lifetime of the system, as Exudyn requires."""
    from exudyn.advancedUtilities import CreateSymbolicUserFunction
    uf = CreateSymbolicUserFunction(mbs, fn, name, itemTypeName=item_type)
    mbs.variables.setdefault("_symbolic_user_functions", []).append(uf)
    return uf


def _bodies(exu, mbs, model: Model):
    """One Exudyn rigid body (Euler parameters) per DSNM link at the model's start state."""
    from exudyn.rigidBodyUtilities import RigidBodyInertia

    nb = model.nb
    y0 = model.y0
    A0 = rotation_matrices(y0[3 * nb:7 * nb].reshape(nb, 4))
    r0 = y0[:3 * nb].reshape(nb, 3)
    bodies = []
    for k, L in enumerate(model.links):
        v = y0[7 * nb + 3 * k:7 * nb + 3 * k + 3]
        w = A0[k] @ y0[10 * nb + 3 * k:10 * nb + 3 * k + 3]
        inertia = RigidBodyInertia(mass=L.mass_kg, inertiaTensor=np.diag(L.inertia_kg_m2))
        bodies.append(mbs.CreateRigidBody(referencePosition=list(r0[k]), referenceRotationMatrix=A0[k],
                                          initialVelocity=list(v), initialAngularVelocity=list(w), inertia=inertia,
                                          gravity=list(model.grav), nodeType=exu.NodeType.RotationEulerParameters))
    return bodies, r0, A0


def _planar_joints(mbs, bodies, r0, A0, model: Model, sym=None) -> None:
    """Benchtop: every spring joint a revolute about the inner link's x axis with a torsional
    spring-damper carrying the CJ law (eq. 3.26–3.27, bending row only). sym (exudyn.symbolic):
    joints without contact get C++ constant stiffness/damping, the bilinear CJ a symbolic law."""
    K = model.sK
    for s, sp in enumerate(model.springs):
        i, j = sp.inner, sp.outer
        pos = r0[i] + A0[i] @ np.array([0, sp.station_m - model.links[i].cm_station_m, 0])
        axis = A0[i][:, 0]
        mbs.CreateRevoluteJoint(bodyNumbers=[bodies[i], bodies[j]], position=list(pos), axis=list(axis),
                                useGlobalFrame=True)
        k0 = float(K[s, 0, 0])
        ka = float(model.sKa[s, 0, 0])
        phisc = float(model.sphisc[s])
        beta = float(model.sbeta[s])

        def torque(mbs_, t, itemNumber, rotation, angularVelocity, stiffness, damping, offset,
                   k0=k0, ka=ka, phisc=phisc, beta=beta):
            on = phisc != 0.0 and rotation / phisc - 1.0 > 0.0
            tq = k0 * rotation + (ka * (rotation - phisc) if on else 0.0)
            return tq + beta * (abs(k0) + (abs(ka) if on else 0.0)) * angularVelocity

        if sym is None:
            mbs.CreateTorsionalSpringDamper(bodyNumbers=[bodies[i], bodies[j]], position=list(pos), axis=list(axis),
                                            useGlobalFrame=True, springTorqueUserFunction=torque)
            continue
        if phisc == 0.0 or ka == 0.0:        # linear: Exudyn's own C++ law, T = k·φ + β|k|·φ̇
            mbs.CreateTorsionalSpringDamper(bodyNumbers=[bodies[i], bodies[j]], position=list(pos), axis=list(axis),
                                            useGlobalFrame=True, stiffness=k0, damping=beta * abs(k0))
            continue

        def law(k0, ka, phisc, beta):
            def sym_torque(mbs_, t, itemNumber, rotation, angularVelocity, stiffness, damping, offset):
                on = sym.IfThenElse(rotation / phisc - 1.0 > 0.0, sym.Real(1.0), sym.Real(0.0))
                return k0 * rotation + on * ka * (rotation - phisc) + beta * (abs(k0) + on * abs(ka)) * angularVelocity
            return sym_torque

        sym_torque = law(k0, ka, phisc, beta)
        mbs.CreateTorsionalSpringDamper(bodyNumbers=[bodies[i], bodies[j]], position=list(pos), axis=list(axis),
                                        useGlobalFrame=True, springTorqueUserFunction=_symbolic(
                                            mbs, sym_torque, "springTorqueUserFunction",
                                            "ObjectConnectorTorsionalSpringDamper"))


def _spatial_joints(exu, mbs, base, bodies, r0, A0, model: Model) -> None:
    """Spherical joints with the 3-D spring law at every spring joint; for a full wing the DS root
    spherical joint (on ``base``: ground, or the free body) and the LES–DS collar."""
    def glob(k, station):
        return r0[k] + A0[k] @ model.station_offset(k, model.links[k].spar, station)

    for s, sp in enumerate(model.springs):
        i, j = sp.inner, sp.outer
        pos = glob(i, sp.station_m)
        mbs.CreateSphericalJoint(bodyNumbers=[bodies[i], bodies[j]], position=list(pos), useGlobalFrame=True)
        # joint 0 frame = inner link frame turned by the rest relative rotation (= outer link frame at rest)
        HT = np.eye(4)
        HT[:3, :3] = model.sR0[s]
        HT[:3, 3] = A0[i].T @ (pos - r0[i])
        m0 = mbs.AddMarker(exu.itemInterface.MarkerBodyRigid(bodyNumber=bodies[i], localHT=HT))
        m1 = mbs.AddMarker(exu.itemInterface.MarkerBodyRigid(
            bodyNumber=bodies[j], localPosition=list(A0[j].T @ (pos - r0[j]))))
        mbs.AddObject(exu.itemInterface.ObjectConnectorRigidBodySpringDamper(
            markerNumbers=[m0, m1], stiffness=np.zeros((6, 6)), damping=np.zeros((6, 6)),
            springForceTorqueUserFunction=_spring_law(model.sK[s], model.sKa[s], model.sphisc[s], model.sqsc[s],
                                                      model.sbeta[s]),
            visualization=exu.itemInterface.VObjectConnectorRigidBodySpringDamper(show=False)))
    lay = model.layout
    if lay.kind == "full":
        ds = [k for k, L in enumerate(model.links) if L.spar == "ds"]
        les = [k for k, L in enumerate(model.links) if L.spar == "les"]
        mbs.CreateSphericalJoint(bodyNumbers=[base, bodies[ds[0]]], position=list(lay.ds_root), useGlobalFrame=True)
        dtip = ds[-1]
        lk = model.link_at("les", lay.interface_station_m)
        assert lk in les
        ip = glob(lk, lay.interface_station_m)
        # collar: marker 0 on the DS tip link (axes = its frame), marker 1 on the LES link; free: rotation
        # about the DS z axis and sliding along the DS axis (y)
        mbs.CreateGenericJoint(bodyNumbers=[bodies[dtip], bodies[lk]], position=list(ip), rotationMatrixAxes=A0[dtip],
                               constrainedAxes=[1, 0, 1, 1, 1, 0], useGlobalFrame=True)
