"""Optional CalculiX backend (Debian `calculix-ccx`, used when `ccx` is on PATH).

The same mesh (C3D10, whose node order equals ours), material, contact and
loads are written as an .inp deck, run with ``ccx`` and the .dat output parsed:
- root nodes: *BOUNDARY 1–3 fixed; tip nodes: *RIGID BODY with a reference
  node at the tip-face centroid and a rotation node carrying the moments
  (*CLOAD on DOFs 1–3 of the rotation node; its displacement is the rotation
  vector, the same definition as the native solver's);
- material: St Venant–Kirchhoff → *ELASTIC; the multilinear Delrin law has no
  CalculiX twin, so it is written as *ELASTIC + *PLASTIC with the same
  uniaxial curve (identical under monotonic loading at small strain, which is
  what the CCM cases are; documented in docs/decisions.md);
- contact: *CONTACT PAIR, TYPE=SURFACE TO SURFACE, slave = gap_tip_side faces,
  master = gap_root_side faces, *SURFACE BEHAVIOR linear penalty with the
  same normal stiffness per unit area (penalty·E/h) as the native solver;
- each load case a *STEP, NLGEOM, with fixed increments matching the native
  case's increments (preload step, then ramp), so both engines report the
  same load levels.
"""
from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from solvers.progress import Progress, report

from .material import LinearElastic, MultilinearElastic, delrin
from .mesh import as_femesh
from .results import CaseResult, CCMResponse, mass_properties

__all__ = ["ccx_available", "write_inp", "run_calculix"]

# C3D10 face numbering (CalculiX manual, 1-based corners): F1 1-2-3, F2 1-4-2, F3 2-4-3, F4 3-4-1
_CCX_FACES = {frozenset((0, 1, 2)): 1, frozenset((0, 3, 1)): 2, frozenset((1, 3, 2)): 3, frozenset((2, 3, 0)): 4}


def ccx_available() -> str | None:
    """Path of the ccx executable, or None."""
    return shutil.which("ccx") or shutil.which("ccx_2.20")


def _element_faces(tets: np.ndarray, faces: np.ndarray) -> list[tuple[int, int]]:
    """Boundary faces (m, ≥3 node ids) -> (element id 1-based, ccx face number)."""
    lookup = {}
    for e, t in enumerate(tets[:, :4].tolist()):
        for key, fno in _CCX_FACES.items():
            lookup[frozenset(t[i] for i in key)] = (e + 1, fno)
    out = []
    for f in faces[:, :3].tolist():
        k = frozenset(f)
        if k not in lookup:
            raise ValueError("a contact face is not a face of any element")
        out.append(lookup[k])
    return out


def _lines(ids, per=8):
    ids = list(ids)
    return "\n".join(", ".join(str(i) for i in ids[k:k + per]) for k in range(0, len(ids), per))


def write_inp(path, mesh, cases, material=None, contact: bool | None = None, contact_penalty: float = 10.0) -> dict:
    """Write the CalculiX deck; return the node numbers of the reference and rotation nodes."""
    material = material or delrin()
    fm = as_femesh(mesh)
    X, T = fm.points_m, fm.tets
    if contact is None:
        contact = "gap_root_side" in fm.faces and "gap_tip_side" in fm.faces
    n = len(X)
    ref, rot = n + 1, n + 2
    tip = fm.nodes["tip"]
    X0 = X[tip].mean(axis=0)
    out = ["*HEADING", "CCM workbench: native-solver cross-check", "*NODE"]
    out += [f"{i + 1}, {x[0]:.12e}, {x[1]:.12e}, {x[2]:.12e}" for i, x in enumerate(X)]
    out += [f"{ref}, {X0[0]:.12e}, {X0[1]:.12e}, {X0[2]:.12e}", f"{rot}, {X0[0]:.12e}, {X0[1]:.12e}, {X0[2]:.12e}"]
    out.append("*ELEMENT, TYPE=C3D10, ELSET=EALL")
    out += [f"{e + 1}, " + ", ".join(str(i + 1) for i in t) for e, t in enumerate(T.tolist())]
    out += ["*NSET, NSET=ROOT", _lines(fm.nodes["root"] + 1), "*NSET, NSET=TIP", _lines(tip + 1),
            "*NSET, NSET=RNODE", str(rot), "*NSET, NSET=REFN", str(ref)]
    E, nu = material.E_pa, material.nu
    out += ["*MATERIAL, NAME=MAT", "*ELASTIC", f"{E:.9e}, {nu}", "*DENSITY", f"{material.rho_kg_m3}"]
    if isinstance(material, MultilinearElastic):
        eq, sig = material._eq, material._sig
        # uniaxial points beyond the linear one: plastic strain = ε − σ/E
        pts = [(s, max(0.0, e - s / E)) for e, s in zip(np.asarray(material.curve)[:, 0], sig)][1:]
        out += ["*PLASTIC"] + [f"{s:.9e}, {p:.9e}" for s, p in pts if p >= 0]
    out += ["*SOLID SECTION, ELSET=EALL, MATERIAL=MAT",
            f"*RIGID BODY, NSET=TIP, REF NODE={ref}, ROT NODE={rot}"]
    if contact:
        from .contact import PenaltyContact
        pc = PenaltyContact(X, fm.faces["gap_tip_side"], fm.faces["gap_root_side"], E, contact_penalty)
        k_area = contact_penalty * E / pc.h                    # N/m³ (pressure per overclosure)
        out += ["*SURFACE, NAME=SLAVE, TYPE=ELEMENT"]
        out += [f"{e}, S{f}" for e, f in _element_faces(T, fm.faces["gap_tip_side"])]
        out += ["*SURFACE, NAME=MASTER, TYPE=ELEMENT"]
        out += [f"{e}, S{f}" for e, f in _element_faces(T, fm.faces["gap_root_side"])]
        out += ["*CONTACT PAIR, INTERACTION=GAPI, TYPE=SURFACE TO SURFACE", "SLAVE, MASTER",
                "*SURFACE INTERACTION, NAME=GAPI", "*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=LINEAR",
                f"{k_area:.6e}"]
    out += ["*BOUNDARY", "ROOT, 1, 3"]
    i_model_end = len(out)
    tpoints: dict = {}
    levels = []
    for c in cases:
        steps = []
        pre = np.asarray(c.preload_nm, float)
        ramp = np.asarray(c.moment_nm, float)
        if np.any(pre):
            steps.append((pre, c.preload_steps, "preload"))
        steps.append((pre + ramp, c.n_steps, "ramp"))
        first = True
        for target, nsteps, kind in steps:
            dt = 1.0 / nsteps
            out += [f"*STEP, NLGEOM, INC=1000", "*STATIC, DIRECT" if False else "*STATIC",
                    f"{dt:.6g}, 1.0, {dt / 4096:.6g}, {dt:.6g}"]
            # loads (OP=NEW restarts from zero loads of this step; the deformed state carries over)
            out.append("*CLOAD, OP=NEW")
            for i in range(3):
                out.append(f"{rot}, {i + 1}, {target[i]:.9e}")
            if first and len(levels):
                pass
            tp = f"TP{nsteps}"
            tpoints[tp] = [f"*TIME POINTS, NAME={tp}", _lines([f"{(i + 1) * dt:.9g}" for i in range(nsteps)])]
            out += [f"*NODE PRINT, NSET=RNODE, TIME POINTS={tp}", "U", "*END STEP"]
            levels.append((c.name, kind, nsteps))
            first = False
        # return to the unloaded state between cases: unload step
        out += ["*STEP, NLGEOM, INC=1000", "*STATIC", "0.25, 1.0, 0.005, 0.25", "*CLOAD, OP=NEW"]
        out += [f"{rot}, {i + 1}, 0.0" for i in range(3)]
        out += ["*NODE PRINT, NSET=RNODE, FREQUENCY=1", "U", "*END STEP"]
        levels.append((c.name, "unload", 4))
    out[i_model_end:i_model_end] = [ln for v in tpoints.values() for ln in v]
    Path(path).write_text("\n".join(out) + "\n")
    return {"ref": ref, "rot": rot, "levels": levels, "ndof": 3 * n}


_BLOCK = re.compile(r"displacements \(vx,vy,vz\) for set RNODE and time\s+([0-9.Ee+-]+)")


def _parse_dat(text: str) -> list[tuple[float, np.ndarray]]:
    """Rotation-node displacement (rotation vector) after every printed increment."""
    res = []
    lines = text.splitlines()
    for i, line in enumerate(lines):
        m = _BLOCK.search(line)
        if m:
            for j in range(i + 1, min(i + 5, len(lines))):
                parts = lines[j].split()
                if len(parts) == 4:
                    res.append((float(m.group(1)), np.array([float(v) for v in parts[1:]])))
                    break
    return res


def run_calculix(mesh, cases, material=None, progress: Progress | None = None, workdir=None,
                 contact: bool | None = None, contact_penalty: float = 10.0, keep: bool = False, **_ignored):
    """Run the cases in CalculiX; return a CCMResponse with curves (tip rotations only;
    stress fields are not parsed: peak von Mises is NaN)."""
    stopping = [c.name for c in cases if getattr(c, "stop_von_mises_pa", None) is not None]
    if stopping:
        raise ValueError(f"load cases {stopping}: stop_von_mises_pa is not supported by the CalculiX backend "
                         "(it parses no stresses); give the ramp's moment instead")
    exe = ccx_available()
    if exe is None:
        raise RuntimeError("CalculiX (ccx) is not on PATH; install Debian package calculix-ccx")
    material = material or delrin()
    t0 = time.perf_counter()
    tmp = Path(workdir) if workdir else Path(tempfile.mkdtemp(prefix="ccx_"))
    tmp.mkdir(parents=True, exist_ok=True)
    info = write_inp(tmp / "job.inp", mesh, cases, material, contact, contact_penalty)
    report(progress, 0.05, "ccx running")
    env = dict(os.environ, OMP_NUM_THREADS=os.environ.get("OMP_NUM_THREADS", "1"))
    proc = subprocess.run([exe, "-i", "job"], cwd=tmp, capture_output=True, text=True, env=env)
    dat = (tmp / "job.dat").read_text() if (tmp / "job.dat").exists() else ""
    blocks = _parse_dat(dat)
    # CalculiX prints the total time; every step has period 1, so step k spans (k, k + 1]
    n_steps_total = len(info["levels"])
    steps = [[] for _ in range(n_steps_total)]
    for tval, v in blocks:
        k = min(max(int(math.ceil(tval - 1e-9)) - 1, 0), n_steps_total - 1)
        if steps[k] and abs(steps[k][-1][0] - (tval - k)) < 1e-9:
            steps[k][-1] = (tval - k, v)          # the step end is printed twice
        else:
            steps[k].append((tval - k, v))
    fm = as_femesh(mesh)
    mp = mass_properties(fm.points_m, fm.tets, material.rho_kg_m3)
    out = {}
    k = 0
    err_tail = "\n".join((proc.stdout + proc.stderr).splitlines()[-5:])
    prev_rot = np.zeros(3)
    for c in cases:
        pre = np.asarray(c.preload_nm, float)
        ramp = np.asarray(c.moment_nm, float)
        moments, rots, curve = [np.zeros(3)], [np.zeros(3)], []
        ok = True
        phases = ([("preload", pre, np.zeros(3), c.preload_steps)] if np.any(pre) else []) + \
                 [("ramp", ramp, pre, c.n_steps)]
        for pname, target, base, nsteps in phases:
            blk = steps[k] if k < len(steps) else []
            k += 1
            if pname == "ramp":
                curve.append([0.0, *rots[-1]])
            done = 0.0
            for tval, v in blk:
                moments.append(base + tval * target)
                rots.append(v.copy())
                if pname == "ramp":
                    curve.append([tval * target[c.curve_axis], *v])
                done = tval
            if done < 1.0 - 1e-6:
                ok = False
                break
        k += 1  # unload step
        if not ok:
            # keep counting consistent when ccx stopped: remaining steps are missing anyway
            pass
        status = "converged" if ok else f"CalculiX stopped before the end of case {c.name!r}: {err_tail}"
        tip = rots[-1]
        nn = fm.n_nodes
        out[c.name] = CaseResult(c.name, np.array(moments), np.array(rots), np.array(curve) if curve else np.zeros((0, 4)),
                                 np.asarray(tip), float("nan"), np.full(len(fm.tets), np.nan),
                                 np.full(nn, np.nan), np.zeros((nn, 3)), ok, status, (), 0)
        if not ok:
            break
    if not keep and workdir is None:
        shutil.rmtree(tmp, ignore_errors=True)
    report(progress, 1.0, "ccx done")
    return CCMResponse(out, mp.mass_kg, mp.volume_m3, mp.centroid_m, mp.inertia_kg_m2, info["ndof"] - 3 * len(fm.nodes["root"]),
                       time.perf_counter() - t0, "calculix", fm.points_m, fm.tets)
