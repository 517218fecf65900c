"""The same DSNM model built in Exudyn (independent engine for tests and benchmarks).

Optional: needs the ``exudyn`` package (test extra). Supports LES-only models
(benchtop, clamped body) whose motion is planar — a driver about the body x
axis, gravity in the y–z plane, uncoupled joints — so every spring joint acts
as a revolute joint about the link x axis with the bilinear torque of eq. 3.26
and the damping of eq. 3.29 on φ. Links are Exudyn rigid bodies with Euler
parameters, the driver is a generic joint with a prescribed rotation offset,
and Exudyn's implicit generalized-α integrator (fixed step) solves the DAE.
"""
from __future__ import annotations

import math

import numpy as np

from .model import Model
from .trajectory import rotation_matrices

__all__ = ["simulate_exudyn"]


def simulate_exudyn(model: Model, t_end: float, step: float = 2e-4, stations_m=(), spectral_radius: float = 1.0,
                    driver=None):
    """Integrate ``model`` in Exudyn to ``t_end`` (s) with a fixed ``step`` (s).

    Returns (t (nt,), points (nt, n, 3)) for spar-axis points at ``stations_m`` (m from the
    wing root, LES). Raises ValueError for models this builder cannot represent.
    """
    import exudyn as exu
    from exudyn.itemInterface import SensorBody
    from exudyn.rigidBodyUtilities import RigidBodyInertia

    lay = model.layout
    if lay.kind != "benchtop":
        raise ValueError("simulate_exudyn builds LES-only (benchtop) models")
    K = model.sK
    if np.any(np.abs(K - np.einsum("sii->si", K)[:, :, None] * np.eye(3)) > 0) or \
            np.any(np.abs(model.sKa[:, 1:, :]) > 0) or np.any(np.abs(model.sKa[:, :, 1:]) > 0):
        raise ValueError("simulate_exudyn needs uncoupled joints (planar bending)")
    if abs(model.grav[0]) > 0:
        raise ValueError("simulate_exudyn needs gravity in the y-z plane")
    drv = model.driver if driver is None else driver

    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    ground = mbs.CreateGround(referencePosition=[0, 0, 0])
    nb = model.nb
    y0 = model.y0
    A0 = rotation_matrices(y0[3 * nb:7 * nb].reshape(nb, 4))
    bodies = []
    for k, L in enumerate(model.links):
        r = y0[3 * k:3 * k + 3]
        v = y0[7 * nb + 3 * k:7 * nb + 3 * k + 3]
        w = A0[k] @ y0[10 * nb + 3 * k:10 * nb + 3 * k + 3]
        Ix, Iy, Iz = L.inertia_kg_m2
        inertia = RigidBodyInertia(mass=L.mass_kg, inertiaTensor=np.diag([Ix, Iy, Iz]))
        b = mbs.CreateRigidBody(referencePosition=list(r), referenceRotationMatrix=A0[k], initialVelocity=list(v),
                                initialAngularVelocity=list(w), inertia=inertia, gravity=list(model.grav),
                                nodeType=exu.NodeType.RotationEulerParameters)
        bodies.append(b)

    # driver: all 6 joint coordinates locked, rotation about x prescribed (eq. 3.6 FRRD)
    def offset(mbs_, t, itemNumber, pars):
        return [0, 0, 0, float(drv(t)[0]), 0, 0]

    phi0 = float(drv(0.0)[0])
    root = model.root_link
    mbs.CreateGenericJoint(bodyNumbers=[ground, bodies[root]], position=list(model.wing_root),
                           rotationMatrixAxes=np.eye(3), constrainedAxes=[1, 1, 1, 1, 1, 1], useGlobalFrame=True,
                           offsetUserFunction=offset)
    if abs(phi0) > 1e-12:
        raise ValueError("simulate_exudyn expects the driver at 0 at t = 0 (phase A)")

    for s, sp in enumerate(model.springs):
        i, j = sp.inner, sp.outer
        Ai = A0[i]
        pos = y0[3 * i:3 * i + 3] + Ai @ np.array([0, sp.station_m - model.links[i].cm_station_m, 0])
        axis = Ai[:, 0]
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

        mbs.CreateTorsionalSpringDamper(bodyNumbers=[bodies[i], bodies[j]], position=list(pos), axis=list(axis),
                                        useGlobalFrame=True, springTorqueUserFunction=torque)

    sensors = []
    for st in stations_m:
        k = model.link_at("les", st)
        loc = [0.0, st - model.links[k].cm_station_m, 0.0]
        sensors.append(mbs.AddSensor(SensorBody(bodyNumber=bodies[k], localPosition=loc, storeInternal=True,
                                                    outputVariableType=exu.OutputVariableType.Position)))
    mbs.Assemble()
    ss = exu.SimulationSettings()
    n = int(round(t_end / step))
    ss.timeIntegration.numberOfSteps = n
    ss.timeIntegration.endTime = t_end
    ss.timeIntegration.generalizedAlpha.spectralRadius = spectral_radius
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
