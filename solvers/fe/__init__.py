"""Quasi-static nonlinear FE of a CCM with self-contact (SPEC §4–5; dissertation §2.3, §5.3).

Front door: :func:`joint_from_design` runs design → mesh → load cases → FE → CJ in
one place (``workbench cj``, the app's "make compliant joint" job and the wing-FE
sensitivities all go through it). The engine is :mod:`solvers.fe.solver`
(:class:`~solvers.fe.solver.FESolver`), the independent twin :mod:`solvers.fe.calculix`,
the value types :mod:`solvers.fe.results`, the CJ fit :mod:`solvers.fe.cj`.
Nothing heavy is imported here until a function is called.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Optional, Union

if TYPE_CHECKING:  # pragma: no cover
    from geometry.ccm import CCMDesign
    from solvers.progress import Progress

    from .cj import CJExtraction

__all__ = ["joint_from_design", "mesh_design"]


def mesh_design(design: "CCMDesign", mesh: Union[str, dict, object] = "default"):
    """The FE mesh of a design: ``mesh`` is a density name of
    :data:`geometry.mesh.MESH_DENSITIES_M` ("coarse", "default", "fine"), a dict of
    :func:`geometry.mesh.mesh_ccm` sizes (size_m, hinge_size_m, gap_size_m, metres; and
    rigid_bores, see there), or a
    ready mesh (anything with points_m, tets, face_groups), returned as it is."""
    from geometry.mesh import mesh_ccm, mesh_density_kwargs
    if isinstance(mesh, str):
        return mesh_ccm(design, **mesh_density_kwargs(mesh))
    if isinstance(mesh, dict):
        allowed = {"size_m", "hinge_size_m", "gap_size_m", "rigid_bores"}
        extra = set(mesh) - allowed
        if extra:
            raise ValueError(f"mesh sizes {sorted(extra)} are not allowed; use {sorted(allowed)} (metres)")
        return mesh_ccm(design, **mesh)
    if all(hasattr(mesh, a) for a in ("points_m", "tets", "face_groups")):
        return mesh
    raise ValueError(f"mesh = {mesh!r} is not allowed: give a density name ('coarse', 'default', 'fine'), "
                     "a dict of sizes or a TetMesh")


def joint_from_design(design: "CCMDesign", mesh: Union[str, dict, object] = "default", steps: int = 10, *,
                      material=None, bending_nm: Optional[float] = None, beta_s: float = 0.0014,
                      to_yield: bool = True, progress: "Progress | None" = None) -> "CJExtraction":
    """The compliant joint (SPEC §5) of a CCM design, from its FE.

    design: geometry.ccm.CCMDesign; mesh: see :func:`mesh_design`; steps: load
    increments of the bending ramps (the twist and sweep cases take half as many, ≥ 2);
    material: a law of :mod:`solvers.fe.material` (default Delrin, App. C);
    bending_nm: the moment of the CJ cases (default :data:`solvers.fe.results.CJ_BENDING_NM`,
    App. A.2's 0.635 N·m); to_yield (default): every ramp runs from zero until the peak von
    Mises stress passes the material's yield (45 MPa, App. C), capped at 3 × bending_nm, as
    §3.6.2 took the CJ stiffness from the FE; False: ramps to bending_nm only;
    beta_s: the CJ damping β (s).
    Load cases: :func:`solvers.fe.results.cj_cases` (independent moments, §5.6.1);
    the fit: :func:`solvers.fe.cj.cj_from_response`. The returned extraction carries the
    joint, the bilinear fit and the FE response it came from (``.response``).
    """
    from geometry.ccm import CCMDesign
    from geometry.validate import check_positive, check_range

    from .cj import cj_from_response
    from .results import CJ_BENDING_NM, CJ_STOP_VON_MISES_PA, cj_cases
    from .solver import FESolver
    if not isinstance(design, CCMDesign):
        raise ValueError(f"design must be a geometry.ccm.CCMDesign, got {type(design).__name__}")
    steps = int(check_range("steps", steps, 2, 200))
    check_positive("beta_s", beta_s, "s", allow_zero=True)
    m = mesh_design(design, mesh)
    stop = None
    if to_yield:
        stop = getattr(material, "yield_pa", None) or CJ_STOP_VON_MISES_PA
    cases = cj_cases(CJ_BENDING_NM if bending_nm is None else bending_nm, n_steps=steps, stop_von_mises_pa=stop)
    resp = FESolver(m, material).run(cases, progress)
    ex = cj_from_response(resp, length_m=design.length_m, beta_s=beta_s, name=getattr(design, "name", ""))
    if design.as_made:
        # the mesh facets the spar bores coarsely; the joint carries the exact solid's mass (eq. 2.3)
        import dataclasses

        from geometry.ccm import build_solid
        rho = (material.rho_kg_m3 if material is not None else None) or resp.mass_kg / resp.volume_m3
        ex = dataclasses.replace(ex, joint=dataclasses.replace(ex.joint, mass_kg=rho * build_solid(design).volume_m3))
    return ex
