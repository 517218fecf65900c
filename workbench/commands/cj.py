"""`workbench cj`: compliant joint from the CCM FE (SPEC §9, §5).

json: ks_nm_per_rad (3x3), ka_rel (3x3), phi_sc_deg, beta, mass_g, r2, length_mm, inertia_kg_m2,
converged, dofs. The chain design → mesh → load cases → FE → CJ is
:func:`solvers.fe.joint_from_design`.
"""
from __future__ import annotations

import argparse

from workbench.commands._design import add_design_arguments, design_from_args
from workbench.commands.fe import add_mesh_arguments, material_for


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_design_arguments(parser)
    add_mesh_arguments(parser)
    parser.set_defaults(bending=None)  # None: the CJ cases' own maximum (solvers.fe.results.CJ_BENDING_NM)
    parser.add_argument("--beta", type=float, default=0.0014, help="damping coefficient β, s (default 0.0014)")


def run(args, progress) -> dict:
    from solvers.fe import joint_from_design
    design = design_from_args(args)
    ext = joint_from_design(design, mesh=args.mesh, steps=args.steps, material=material_for(args),
                            bending_nm=args.bending, beta_s=args.beta, progress=progress)
    out = ext.to_json()
    out["converged"] = all(c.converged for c in ext.response.cases.values())
    out["dofs"] = ext.response.dofs
    return out
