"""Benchmark: CCM solid build and quadratic tet mesh over the reference designs.

Prints the median build time of a solid (manifold3d, with the validity checks)
and of a default quadratic mesh (gmsh), each as a ratio to its target (solid
≤ 50 ms so a slider feels live; mesh ≤ 5 s on the 2-core machine), and the
ratio against a peer doing the same work in the same run: the same features
cut by OpenCASCADE (through gmsh) for the solid. Ratios < 1 beat the target.

    OPENBLAS_NUM_THREADS=1 python benchmarks/geometry.py [--repeats N] [--no-mesh]
"""
from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from geometry.ccm import DESIGN_PRESETS, build_solid  # noqa: E402
from geometry.mesh import mesh_ccm  # noqa: E402
from geometry.occ import occ_volume_m3  # noqa: E402

SOLID_TARGET_S = 0.050
MESH_TARGET_S = 5.0


def timed(fn, repeats: int) -> float:
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--no-mesh", action="store_true")
    a = ap.parse_args()
    solid_t, raw_t, occ_t, mesh_t = [], [], [], []
    for name, d in DESIGN_PRESETS.items():
        build_solid(d)  # warm up
        s = timed(lambda: build_solid(d), a.repeats)
        r = timed(lambda: build_solid(d, check=False).volume_m3, a.repeats)
        o = timed(lambda: occ_volume_m3(d), 1)
        solid_t.append(s), raw_t.append(r), occ_t.append(o)
        line = f"{name:10s} solid {s * 1e3:7.1f} ms (no checks {r * 1e3:6.1f} ms)  OCC peer {o * 1e3:7.0f} ms"
        if not a.no_mesh:
            m = None

            def mesh():
                nonlocal m
                m = mesh_ccm(d, order=2)
            t = timed(mesh, 1)
            mesh_t.append(t)
            line += f"  quadratic mesh {t:5.2f} s ({m.dofs} DOF, {m.n_elements} tets)"
        print(line, flush=True)
    ms, mr, mo = statistics.median(solid_t), statistics.median(raw_t), statistics.median(occ_t)
    print(f"median solid build          {ms * 1e3:8.1f} ms   ratio to 50 ms target: {ms / SOLID_TARGET_S:6.2f}")
    print(f"median OCC build / manifold {mo / ms:8.1f} x    (same features, same run)")
    print(f"validity checks cost        {ms / mr:8.2f} x    the bare build")
    if mesh_t:
        mm = statistics.median(mesh_t)
        print(f"median quadratic mesh       {mm:8.2f} s    ratio to 5 s target:  {mm / MESH_TARGET_S:6.2f}")
    print(f"load average now: {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores (ratios to targets assume an idle machine)")


if __name__ == "__main__":
    main()
