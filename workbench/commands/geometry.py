"""``workbench geometry``: build a CCM solid; report length, mass, volume (SPEC §9).

json: length_mm, mass_g, volume_mm3, watertight, params (+ export when --export).
``--export FILE.stl|.3mf|.glb`` writes the solid (STL/3MF in mm, GLB in m).
"""
from __future__ import annotations

import argparse
from pathlib import Path

from geometry.ccm import EXPORT_FORMATS, build_solid

from ._design import add_design_arguments, design_from_args


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_design_arguments(parser)
    parser.add_argument("--export", metavar="FILE", help=f"write the solid ({'|'.join(EXPORT_FORMATS)})")


def run(args: argparse.Namespace, progress=None) -> dict:
    design = design_from_args(args)
    if args.export is not None:
        p = Path(args.export)
        if p.suffix.lower() not in EXPORT_FORMATS:
            raise ValueError(f"--export {args.export!r}: extension {p.suffix or '(none)'!r} is not one of "
                             f"{list(EXPORT_FORMATS)}")
    if progress is not None:
        progress(0.0, "building solid")
    solid = build_solid(design)
    out = {
        "length_mm": solid.length_m * 1e3,
        "mass_g": solid.mass_kg * 1e3,
        "volume_mm3": solid.volume_m3 * 1e9,
        "watertight": solid.watertight,
        "params": design.to_deg_mm() | ({"name": design.name} if design.name else {}),
    }
    if args.export is not None:
        out["export"] = str(solid.export(args.export))
    if progress is not None:
        progress(1.0, "done")
    return out
