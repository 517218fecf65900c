"""The CCM FE: availability, mesh densities, the FE job and "make compliant joint" (FE → CompliantJoint)."""
from __future__ import annotations

import numpy as np

from solvers.progress import Progress, report

from .common import _module, ccm_module

def cj_job_available() -> bool:
    """True when the FE can turn a CCM design into a CompliantJoint (solvers.fe.cj)."""
    m = _module("solvers.fe.cj")
    return m is not None and hasattr(m, "cj_from_response")


def fe_available() -> bool:
    return _module("solvers.fe.solver") is not None and _module("geometry.mesh") is not None


#: mesh densities of the FE tab: name → (size, hinge size, gap size) in mm (None: geometry.mesh default)
FE_MESHES = {"coarse": (4.0, 2.0, 2.0), "default": (None, None, None), "fine": (1.2, 0.8, 0.5)}


def _fe_mesh(design, mesh: str):
    from solvers.fe import mesh_design
    return mesh_design(design, mesh)


def run_fe_job(design: dict, case: str, mesh: str = "default", steps: int = 10, *,
               progress: Progress | None = None) -> dict:
    """Job: mesh the design (geometry.mesh) and run the CCM FE (solvers.fe.solve_ccm) for
    "upstroke", "downstroke" or "both" (0.635 N·m bending, 0.1 N·m sweep; SPEC §5).

    Returns the ``workbench fe`` JSON plus display data: points_m (n, 3), surface faces
    (f, 3), and per case displacement_m (n, 3) and nodal_von_mises_pa (n,).
    """
    from solvers.fe.mesh import boundary_faces
    from solvers.fe.solver import solve_ccm, standard_cases
    d = ccm_module().CCMDesign.from_dict(design)
    report(progress, 0.0, "meshing the CCM")
    m = _fe_mesh(d, mesh)
    resp = solve_ccm(m, standard_cases(0.635, 0.1, int(steps), which=case), progress=progress)
    out = resp.to_json()
    out["points_m"] = np.asarray(resp.points_m, float)
    out["faces"] = np.asarray(boundary_faces(np.asarray(resp.tets))[:, :3], np.int64)   # corner triangles of the P2 faces
    out["fields"] = {n: {"displacement_m": np.asarray(c.displacement_m, float),
                         "nodal_von_mises_pa": np.asarray(c.nodal_von_mises_pa, float)} for n, c in resp.cases.items()}
    return out


def cj_from_design_job(design: dict, mesh: str = "default", steps: int = 10, *,
                       progress: Progress | None = None) -> dict:
    """Job: FE of the design's CCM (bending ±, twist, sweep) → CompliantJoint dict
    (solvers.fe.cj.cj_from_response; the same cases as ``workbench cj``)."""
    return cj_job(design, mesh, steps, progress=progress)["joint"]


def cj_job(design: dict, mesh: str = "default", steps: int = 10, *, progress: Progress | None = None) -> dict:
    """Job: "make compliant joint" — ``solvers.fe.joint_from_design`` (the CJ load cases, FE and
    fit of ``workbench cj``; one path).

    Returns joint (CompliantJoint.to_dict), fit (bilinear eq. 3.26: k_nm_per_rad, ka_rel,
    phi_sc_rad, r2), theta_per_phi / psi_per_phi (eq. 5.9 slopes), and the response the CJ came
    from: cases {name: {curve (n, 4) [moment N·m, φ, θ, ψ rad], moments_nm (n, 3), rotations_rad
    (n, 3), converged}}, mass_kg, inertia_kg_m2, length_m; and mesh, steps.
    """
    from solvers.fe import joint_from_design
    d = ccm_module().CCMDesign.from_dict(design)
    report(progress, 0.0, "meshing the CCM")
    ex = joint_from_design(d, mesh=mesh, steps=int(steps), beta_s=0.0014, progress=progress)
    resp = ex.response
    f = ex.fit
    return {"joint": ex.joint.to_dict(),
            "fit": {"k_nm_per_rad": float(f.k_nm_per_rad), "ka_rel": float(f.ka_rel),
                    "phi_sc_rad": float(f.phi_sc_rad), "r2": float(f.r2)},
            "theta_per_phi": float(ex.theta_per_phi), "psi_per_phi": float(ex.psi_per_phi),
            "response": {"cases": {n: {"name": n, "curve": np.asarray(c.curve, float),
                                       "moments_nm": np.asarray(c.moments_nm, float),
                                       "rotations_rad": np.asarray(c.rotations_rad, float),
                                       "converged": bool(c.converged)} for n, c in resp.cases.items()},
                         "mass_kg": float(resp.mass_kg), "inertia_kg_m2": np.asarray(resp.inertia_kg_m2, float),
                         "length_m": float(d.length_m)},
            "mesh": mesh, "steps": int(steps)}
