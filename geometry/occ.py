"""The same CCM features built by a second, independent engine: OpenCASCADE (via gmsh).

Used only as a cross-check (volume with exact circles, tests) and as the peer in
``benchmarks/geometry.py``; the workbench builds with manifold3d
(:func:`geometry.ccm.build_solid`). Same frames and feature definitions as
``geometry.ccm`` (joint frame J, tools extended past the circumscribed circle).
"""
from __future__ import annotations

import math

import numpy as np

from .ccm import CCMDesign, _frame_matrix_mm, _tool_extents_mm
from .mesh import _Gmsh

__all__ = ["occ_volume_m3"]


def occ_volume_m3(d: CCMDesign) -> float:
    """Volume (m³) of the CCM solid built with OpenCASCADE booleans and true circles."""
    mm = 1e3
    L, lw = d.length_m * mm, d.lw_m * mm
    ri, ro, c, g = d.inner_radius_m * mm, d.outer_radius_m * mm, d.clearance_m * mm, d.gap_m * mm
    ha, depth, rise = _tool_extents_mm(d)
    T = _frame_matrix_mm(d)
    cphi, sphi = math.cos(d.phi_c_rad), math.sin(d.phi_c_rad)
    to_j = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, cphi, sphi, 0.0], [0.0, -sphi, cphi, 0.0]])
    with _Gmsh() as gmsh:
        occ = gmsh.model.occ
        gmsh.model.add("ccm_occ")
        block = occ.addBox(-lw / 2, 0.0, -lw / 2, lw, L, lw)
        hole = occ.addCylinder(-ha, 0, 0, 2 * ha, 0, 0, ri)
        outer = occ.addCylinder(-ha, 0, 0, 2 * ha, 0, 0, ro)
        window = occ.addBox(-ha, -(ro + c), 0.0, 2 * ha, 2 * (ro + c), depth)
        pocket, _ = occ.cut([(3, window)], [(3, outer)])
        slab = occ.addBox(-ha, 0.0, -g / 2, 2 * ha, rise, g)
        occ.affineTransform([(3, slab)], list(to_j.ravel()))
        tools = [(3, hole), (3, slab)] + pocket
        occ.affineTransform(tools, list(T.ravel()))
        fused, _ = occ.fuse(tools[:1], tools[1:])
        solid, _ = occ.cut([(3, block)], fused)
        occ.synchronize()
        vol = sum(occ.getMass(dim, tag) for dim, tag in solid)
    return vol * 1e-9
