"""Free-flight recordings for the app's Recordings tab (issue 19): the same entry point as
``workbench flight`` (:func:`solvers.kinematics.flight.flight_report`), plus the arrays the tab draws.
No physics here."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from solvers.progress import Progress, report

from .common import _module

#: body outline drawn between the body markers (by label)
BODY_EDGES = (("HEAD", "NOSE"), ("LSH", "RSH"), ("HEAD", "LSH"), ("HEAD", "RSH"), ("NOSE", "LSH"), ("NOSE", "RSH"))


def rig_kind(rig: str | Path) -> str:
    """The ``kind`` of a rig/1 file ("benchtop" / "free_flight"), read as JSON only; "" when unreadable."""
    try:
        d = json.loads(Path(rig).read_text())
        return str(d.get("kind", "")) if isinstance(d, dict) else ""
    except (ValueError, OSError):
        return ""


def flight_edges(labels, setup) -> list[tuple[int, int]]:
    """Index pairs into ``labels`` of the segments to draw: the body outline and, per wing, the
    shoulder marker → spar markers root to tip (the leading-edge spar), and the chord lines to the
    trailing-edge markers."""
    ix = {lab: i for i, lab in enumerate(labels)}
    edges = [(ix[a], ix[b]) for a, b in BODY_EDGES if a in ix and b in ix]
    for side, sh in (("R", "RSH"), ("L", "LSH")):
        chain = [sh] + [lab for lab, _ in sorted(((k, v[1]) for k, v in setup.wing.items() if v[0] == side),
                                                 key=lambda kv: kv[1])]
        edges += [(ix[a], ix[b]) for a, b in zip(chain[:-1], chain[1:]) if a in ix and b in ix]
    edges += [(ix[a], ix[b]) for a, b in setup.trail.items() if a in ix and b in ix]     # chord lines
    return edges


def run_flight_job(recording: str, rig: str, replicates: int = 20, *, progress: Progress | None = None) -> dict:
    """Job: the free-flight analysis of one recording (what ``workbench flight`` runs) and its display
    arrays. Returns {"summary": the command's per-recording JSON, "view": arrays for the scene/plots}."""
    k = _module("solvers.kinematics")
    if k is None:
        raise ValueError("the recordings module (solvers.kinematics) is not available in this build")
    from solvers.kinematics.flight import flight_report
    report(progress, 0.0, "reading the recording")
    rec, rg = k.read_recording(recording), k.read_rig(rig)
    analyses, rep = flight_report([rec], [rg], [Path(recording).stem], replicates=int(replicates),
                                  progress=progress)
    a = analyses[0]
    return {"summary": rep["recordings"][0], "view": flight_view(a)}


def flight_view(a) -> dict:
    """Arrays of a :class:`~solvers.kinematics.flight.FlightAnalysis` for drawing: times (F,), labels,
    positions relative to the CM (F, M, 3) [m, inertial axes], free (F,), windows, cycles, edges, the
    per-frame attitude [deg], and per cycle: mid time, attitude means with 95 % half-widths [deg], C3 + C4
    mean/min/max with 95 % half-widths per wing marker [m]."""
    cm = np.asarray(a.attitude.cm_m, float)
    ok = np.all(np.isfinite(cm), axis=1)
    if ok.any():                                   # frames without a CM keep the nearest valid one
        idx = np.arange(len(cm))
        near = np.interp(idx, idx[ok], idx[ok]).round().astype(int)
        cm = cm[near]
    rel = np.asarray(a.positions_m, float) - cm[:, None, :]
    cyc = {"mid_s": np.array([(s + e) / 2 for _, s, e in a.cycles]),
           "start_s": np.array([s for _, s, _ in a.cycles]), "end_s": np.array([e for _, _, e in a.cycles])}
    for name in ("roll", "pitch", "yaw"):
        cyc[name + "_deg"] = np.degrees(a.per_cycle[name][:, 0])
        cyc[name + "_ci_deg"] = np.degrees(a.half_width(name)[:, 0])
    c34 = {lab: {"value": a.per_cycle["c34:" + lab], "ci": a.half_width("c34:" + lab)} for lab in a.setup.wing}
    return {"times_s": np.asarray(a.times_s, float), "labels": list(a.labels), "rel_m": rel, "cm_m": cm,
            "free": np.asarray(a.free, bool), "windows": list(a.windows), "cycles": list(a.cycles),
            "edges": flight_edges(a.labels, a.setup), "wing_labels": sorted(a.setup.wing),
            "tip": {s: max((v[1], k) for k, v in a.setup.wing.items() if v[0] == s)[1] for s in "RL"},
            "roll_deg": np.degrees(a.attitude.roll_rad), "pitch_deg": np.degrees(a.attitude.pitch_rad),
            "yaw_deg": np.degrees(a.attitude.yaw_rad), "per_cycle": cyc, "c34": c34}
