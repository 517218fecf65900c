"""`workbench fe`: nonlinear FE of a CCM with self-contact (SPEC §9, §4).

json: cases {upstroke|downstroke: tip_deg {phi, theta, psi}, peak_von_mises_pa,
converged, status, curve [[moment_nm, phi, theta, psi] (deg)]}, mass_g, dofs,
seconds, backend.
"""
from __future__ import annotations

import argparse

from workbench.commands._design import add_design_arguments, design_from_args

from geometry.mesh import MESH_DENSITIES_M

#: the named densities in mm (kept for callers of this module; the source is geometry.mesh)
MESH_SIZES_MM = {k: tuple(None if v is None else v * 1e3 for v in s) for k, s in MESH_DENSITIES_M.items()}


def add_mesh_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--mesh", choices=tuple(MESH_SIZES_MM), default="default",
                        help="mesh density (default: geometry.mesh defaults, converged per Fig. 2.9)")
    parser.add_argument("--steps", type=int, default=10, help="load increments per case (default 10)")
    parser.add_argument("--bending", type=float, default=0.635, help="bending moment N·m (default 0.635)")
    parser.add_argument("--sweep", type=float, default=0.1, help="constant sweep moment N·m (default 0.1)")
    parser.add_argument("--material", choices=("delrin", "delrin_linear"), default="delrin")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_design_arguments(parser)
    parser.add_argument("--case", choices=("upstroke", "downstroke", "both"), default="both")
    parser.add_argument("--backend", choices=("native", "calculix"), default="native")
    add_mesh_arguments(parser)


def mesh_for(args, progress=None):
    from solvers.fe import mesh_design
    design = design_from_args(args)
    return design, mesh_design(design, args.mesh)


def material_for(args):
    from solvers.fe.material import delrin, delrin_linear
    return delrin() if args.material == "delrin" else delrin_linear()


def run(args, progress) -> dict:
    from solvers.fe.solver import solve_ccm, standard_cases
    if not 1 <= args.steps <= 200:
        raise ValueError(f"--steps = {args.steps} is outside the allowed range [1, 200]")
    design, mesh = mesh_for(args, progress)
    cases = standard_cases(args.bending, args.sweep, args.steps, which=args.case)
    resp = solve_ccm(mesh, cases, material_for(args), backend=args.backend, progress=progress)
    out = resp.to_json()
    out["design"] = design.to_deg_mm() if hasattr(design, "to_deg_mm") else str(design)
    return out
