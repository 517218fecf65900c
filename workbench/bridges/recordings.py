"""Recordings (solvers.kinematics): files, the loaded recording for display, the fit and diagnosis jobs and their overlays."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np

from solvers.progress import Progress, report

from .common import _module

def kinematics_module():
    return _module("solvers.kinematics")


def recording_files(folder: str | Path) -> tuple[str, ...]:
    """Recording files (.c3d, .csv) in ``folder``, sorted."""
    return tuple(sorted(p.name for p in Path(folder).iterdir() if p.is_file() and p.suffix.lower() in (".c3d", ".csv")))


def rig_files(folder: str | Path) -> tuple[str, ...]:
    """JSON files in ``folder`` whose schema is rig/1 (read as JSON only, never executed)."""
    import json
    out = []
    for p in sorted(Path(folder).glob("*.json")):
        try:
            if p.stat().st_size < 2_000_000 and json.loads(p.read_text()).get("schema") == "rig/1":
                out.append(p.name)
        except (ValueError, OSError, AttributeError):
            continue
    return tuple(out)


@dataclass(frozen=True)
class RecordingView:
    """A loaded recording for display: times (s), labels, positions (F, M, 3) m (rig frame),
    marker distances along the spar (m) and the cycle facts of its rig."""

    times_s: np.ndarray
    labels: tuple
    positions_m: np.ndarray
    frequency_hz: float
    cycles: int
    noise_floor_pct: float
    rig_kind: str
    #: per label: its distance along the spar from the wing root [m] (the rig's ``markers``), nan if none
    stations_m: tuple = ()
    spar_diameter_m: float = 0.0
    #: the rig's CCM: its centre's distance along the spar [m] and its name (None: a solid spar)
    ccm_station_m: Optional[float] = None
    ccm_name: str = ""

    def spar_segments(self, points_m: np.ndarray, labels: Optional[tuple] = None) -> np.ndarray:
        """(S, 2, 3) line segments joining the spar markers of one frame root → tip in the order of
        their stations (``labels`` of ``points_m``: default the recording's); pairs with a missing
        end (a dropout) are left out, so a gap shows as a gap."""
        pts = np.asarray(points_m, float)
        order = self._spar_order(pts, labels, present_only=False)
        seg = [(pts[a], pts[b]) for (_, a), (_, b) in zip(order[:-1], order[1:])
               if np.all(np.isfinite(pts[a])) and np.all(np.isfinite(pts[b]))]
        return np.array(seg, float).reshape(-1, 2, 3)

    def _spar_order(self, pts: np.ndarray, labels: Optional[tuple], present_only: bool) -> list:
        """(station m, index into pts) of the spar markers among ``labels`` (default the recording's),
        root → tip; with ``present_only`` only those seen in this frame."""
        st = dict(zip(self.labels, self.stations_m))
        labs = self.labels if labels is None else tuple(labels)
        return sorted((st[l], k) for k, l in enumerate(labs) if np.isfinite(st.get(l, np.nan))
                      and (not present_only or np.all(np.isfinite(pts[k]))))

    def ccm_point(self, points_m: np.ndarray, labels: Optional[tuple] = None) -> Optional[np.ndarray]:
        """Where the CCM's centre is in one frame [m]: interpolated between the two spar markers around
        its station (None without a CCM or when they are missing)."""
        if self.ccm_station_m is None:
            return None
        pts = np.asarray(points_m, float)
        have = self._spar_order(pts, labels, present_only=True)
        for (s0, a), (s1, b) in zip(have[:-1], have[1:]):
            if s0 <= self.ccm_station_m <= s1 and s1 > s0:
                w = (self.ccm_station_m - s0) / (s1 - s0)
                return (1 - w) * pts[a] + w * pts[b]
        return None


def load_recording_view(recording: str | Path, rig: str | Path) -> RecordingView:
    """Read a recording (.c3d/.csv) and rig (rig/1) with solvers.kinematics and average its cycles."""
    k = kinematics_module()
    if k is None:
        raise ValueError("the recordings module (solvers.kinematics) is not available in this build")
    rg = k.read_rig(rig)
    rec = k.read_recording(recording)
    ca = k.cycle_average_for_rig(rec, rg)
    to_rig = dict(rg.label_map or {})
    stations = tuple(float(rg.markers.get(to_rig.get(lab, lab), np.nan)) for lab in rec.labels)
    ccm = rg.ccm
    return RecordingView(np.asarray(rec.times_s, float), tuple(rec.labels), np.asarray(rec.positions_m, float),
                         float(ca.frequency_hz), int(len(ca.periods_s)), float(getattr(ca, "noise_floor_pct", np.nan)),
                         str(rg.kind), stations, float(rg.spar_diameter_m),
                         None if ccm is None else float(ccm.center_frac) * float(rg.spar_length_m),
                         "" if ccm is None else str(ccm.name))


def run_fit_job(recording: str, rig: str, pop: int, generations: int, polish: int, max_cycles: int, *,
                progress: Progress | None = None) -> dict:
    """Job: calibrate the DSNM to the recording (``solvers.identify.fit``, the ``workbench fit`` command's call)."""
    from pathlib import Path
    from solvers.identify import fit
    k = kinematics_module()
    report(progress, 0.0, "reading the recording and averaging its cycles")
    f = fit(k.read_recording(recording), k.read_rig(rig), pop=int(pop), generations=int(generations),
            polish=int(polish), max_cycles=int(max_cycles), name=Path(recording).name, progress=progress)
    out = f.summary()
    out["overlay"] = fit_overlay(f.report, f.average)
    return out


def fit_overlay(rep, ca) -> dict:
    """Plot data of a ``solvers.identify.FitReport`` on its CycleAverage ``ca`` (no computation
    beyond selecting): tau (K,), labels (M,), recorded_m / model_m (K, M, 3) [m] relative to the
    root marker (as eq. 3.34 compares them), phase (K,) the segment 'A-B'…'D-A' of each τ
    (``ca.phase_of``), phase_tau {A..D: τ}, and the report's per-phase / per-marker RMSE [%]."""
    ov = rep.overlay
    tau = np.asarray(ov["tau"], float)
    return {"tau": tau, "labels": list(ov["labels"]), "recorded_m": np.asarray(ov["recorded_m"], float),
            "model_m": np.asarray(ov["model_m"], float), "phase": [str(p) for p in ca.phase_of(tau)],
            "phase_tau": {k: float(v) for k, v in dict(ov["phase_tau"]).items()},
            "rmse_pct_per_phase": {k: float(v) for k, v in rep.rmse_pct_per_phase.items()},
            "rmse_pct_per_marker": {k: float(v) for k, v in rep.rmse_pct_per_marker.items()}}


def diagnosis_candidates(text: str) -> Optional[list]:
    """The candidate effects typed in the GUI (comma-separated names of
    ``solvers.identify.REGISTRY``; empty → None, all). Raises ValueError naming the
    unknown name and the allowed ones."""
    names = [t.strip() for t in (text or "").split(",") if t.strip()]
    if not names:
        return None
    from solvers.identify import REGISTRY
    from solvers.identify.effects.structural import is_generated_name
    bad = [n for n in names if n not in REGISTRY and not is_generated_name(n)]
    if bad:
        raise ValueError(f"candidate effects = {bad[0]!r} is not a known effect; allowed: {', '.join(REGISTRY)}")
    return names


def run_diagnosis_job(recording: str, rig: str, candidates: Optional[list] = None, *,
                      progress: Progress | None = None) -> dict:
    """Job: diagnose the recording (solvers.identify.diagnose, as the CLI); returns to_dict(), the note and
    the overlay arrays (recorded mean and the model without / with the found effects)."""
    from solvers.identify import diagnose
    k = kinematics_module()
    report(progress, 0.0, "reading the recording")
    d = diagnose(k.read_recording(recording), k.read_rig(rig), candidates=candidates, progress=progress)
    out = d.to_dict()
    out["note"] = d.note()
    out["overlay"] = {key: (np.asarray(v) if isinstance(v, np.ndarray) else v) for key, v in d.overlay.items()}
    return out
