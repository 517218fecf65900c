"""`workbench cj`: compliant joint from the CCM FE (SPEC §9, §5).

json: ks_nm_per_rad (3x3), ka_rel (3x3), phi_sc_deg, beta, mass_g, r2, length_mm, inertia_kg_m2.
"""
from __future__ import annotations

import argparse

from workbench.commands._design import add_design_arguments
from workbench.commands.fe import add_mesh_arguments, material_for, mesh_for


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_design_arguments(parser)
    add_mesh_arguments(parser)
    parser.add_argument("--beta", type=float, default=0.0014, help="damping coefficient β, s (default 0.0014)")


def run(args, progress) -> dict:
    from solvers.fe.cj import cj_from_response
    from solvers.fe.solver import FESolver, standard_cases
    from geometry.validate import check_positive
    check_positive("beta", args.beta, "s", allow_zero=True)
    design, mesh = mesh_for(args, progress)
    cases = [c for c in standard_cases(args.bending, args.sweep, args.steps, which="all")
             if c.name in ("bend_pos", "bend_neg", "twist", "sweep")]
    resp = FESolver(mesh, material_for(args)).run(cases, progress)
    ext = cj_from_response(resp, length_m=design.length_m, beta_s=args.beta, name=getattr(design, "name", ""))
    out = ext.to_json()
    out["converged"] = all(c.converged for c in resp.cases.values())
    out["dofs"] = resp.dofs
    return out
