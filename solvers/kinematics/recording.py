"""Motion-capture recordings: one :class:`Recording` from C3D or CSV (SPEC §10).

A recording holds sample times (s), marker labels and positions (m, shape
``(n_frames, n_markers, 3)``) in the rig frame of SPEC §1 (x forward, y toward
the right wing tip, z down). A dropout (a marker not seen in a frame) is NaN.

Readers:

* C3D (:func:`read_c3d`, via ezc3d): units from the POINT:UNITS parameter, the
  frame rate from POINT:RATE; samples with a negative residual are dropouts.
* Vicon Nexus "Trajectories" CSV (:func:`read_nexus_csv`): header rows
  (``Trajectories``, the rate, the marker-name row, ``Frame,Sub Frame,X,Y,Z...``,
  the units row), then one row per frame; empty cells are dropouts.
* Long CSV (:func:`read_long_csv`): ``time_s,marker,x_mm,y_mm,z_mm``, one row
  per marker sample; a missing row or an empty/``nan`` cell is a dropout.

Malformed files raise ``ValueError`` naming the file and the line or field.
"""
from __future__ import annotations

import csv
import io
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import numpy as np

from solvers.io import atomic_write_bytes, atomic_write_text

__all__ = [
    "Recording", "read_recording", "read_c3d", "read_nexus_csv", "read_long_csv",
    "write_c3d", "write_long_csv", "write_nexus_csv", "UNIT_TO_M",
]

#: length unit string (as in C3D POINT:UNITS or a CSV units row) -> metres
UNIT_TO_M = {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "dm": 0.1, "in": 0.0254, "ft": 0.3048}


@dataclass(frozen=True, eq=False)
class Recording:
    """A motion-capture recording in SI units.

    Attributes:
        times_s: (n,) strictly increasing sample times [s].
        labels: marker labels, e.g. ``("WR", "S020", ..., "S500")``.
        positions_m: (n, m, 3) marker positions [m] in the rig frame; NaN = dropout.
        source: where it came from (file name or "synthetic"), for reports.
    """

    times_s: np.ndarray
    labels: tuple[str, ...]
    positions_m: np.ndarray
    source: str = ""

    def __post_init__(self) -> None:
        t = np.asarray(self.times_s, dtype=float).reshape(-1)
        p = np.asarray(self.positions_m, dtype=float)
        labels = tuple(str(s) for s in self.labels)
        if p.ndim != 3 or p.shape[2] != 3:
            raise ValueError(f"positions_m has shape {p.shape}; expected (n_frames, n_markers, 3)")
        if p.shape[0] != t.size:
            raise ValueError(f"positions_m has {p.shape[0]} frames but times_s has {t.size}")
        if p.shape[1] != len(labels):
            raise ValueError(f"positions_m has {p.shape[1]} markers but {len(labels)} labels were given")
        if len(set(labels)) != len(labels):
            dup = sorted({s for s in labels if labels.count(s) > 1})
            raise ValueError(f"labels {dup} are repeated; marker labels must be unique")
        if t.size < 2:
            raise ValueError(f"times_s has {t.size} samples; a recording needs at least 2")
        if not np.all(np.isfinite(t)):
            raise ValueError("times_s contains NaN or inf; sample times must be finite")
        if np.any(np.diff(t) <= 0):
            i = int(np.argmax(np.diff(t) <= 0))
            raise ValueError(f"times_s must increase strictly; sample {i + 1} ({t[i + 1]:.6g} s) "
                             f"does not follow {t[i]:.6g} s")
        if np.any(np.isinf(p)):
            raise ValueError("positions_m contains inf; use NaN for dropouts")
        t.setflags(write=False)
        p.setflags(write=False)
        object.__setattr__(self, "times_s", t)
        object.__setattr__(self, "positions_m", p)
        object.__setattr__(self, "labels", labels)

    # -- access ---------------------------------------------------------------
    @property
    def n_frames(self) -> int:
        return int(self.times_s.size)

    @property
    def sample_rate_hz(self) -> float:
        """Mean sample rate [Hz]."""
        return float((self.n_frames - 1) / (self.times_s[-1] - self.times_s[0]))

    def index(self, label: str) -> int:
        try:
            return self.labels.index(label)
        except ValueError:
            raise ValueError(f"marker {label!r} is not in the recording; it has {list(self.labels)}") from None

    def marker(self, label: str) -> np.ndarray:
        """(n, 3) positions of one marker [m] (NaN = dropout)."""
        return self.positions_m[:, self.index(label), :]

    def dropout_fraction(self) -> float:
        """Fraction of marker samples that are missing."""
        return float(np.isnan(self.positions_m[..., 0]).mean())

    def select(self, labels: Sequence[str]) -> "Recording":
        idx = [self.index(s) for s in labels]
        return Recording(self.times_s, tuple(labels), self.positions_m[:, idx, :], self.source)

    def relabel(self, mapping: dict[str, str]) -> "Recording":
        """Rename markers (``{old: new}``); labels not in ``mapping`` are kept."""
        return Recording(self.times_s, tuple(mapping.get(s, s) for s in self.labels),
                         self.positions_m, self.source)


# -- reading ------------------------------------------------------------------
def read_recording(path: str | Path) -> Recording:
    """Read a ``.c3d`` or ``.csv`` recording (Nexus Trajectories or long form, detected)."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".c3d":
        return read_c3d(path)
    if suffix == ".csv":
        text = _read_text(path)
        first = next((ln for ln in text.splitlines() if ln.strip()), "")
        if first.strip().lower().startswith("trajectories"):
            return read_nexus_csv(path, text=text)
        return read_long_csv(path, text=text)
    raise ValueError(f"recording {str(path)!r}: file type {suffix!r} is not supported; use .c3d or .csv")


def _read_text(path: Path) -> str:
    try:
        return path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise ValueError(f"recording {str(path)!r} does not exist") from None
    except UnicodeDecodeError as e:
        raise ValueError(f"recording {str(path)!r} is not UTF-8 text ({e})") from None


def _unit_scale(unit: str, where: str) -> float:
    u = unit.strip().lower()
    if u not in UNIT_TO_M:
        raise ValueError(f"{where}: length unit {unit.strip()!r} is not known; use one of {sorted(UNIT_TO_M)}")
    return UNIT_TO_M[u]


def read_c3d(path: str | Path) -> Recording:
    """Read a C3D file with ezc3d; positions scaled to metres from POINT:UNITS."""
    import ezc3d

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"recording {str(path)!r} does not exist")
    try:
        c = ezc3d.c3d(str(path))
    except Exception as e:  # ezc3d raises RuntimeError/IOError on corrupt files
        raise ValueError(f"recording {str(path)!r} is not a readable C3D file: {e}") from None
    prm = c["parameters"]
    where = f"recording {path.name!r}"
    try:
        labels = [str(s).strip() for s in prm["POINT"]["LABELS"]["value"]]
    except KeyError:
        raise ValueError(f"{where}: parameter POINT:LABELS is missing") from None
    try:
        unit = str(prm["POINT"]["UNITS"]["value"][0])
    except (KeyError, IndexError):
        raise ValueError(f"{where}: parameter POINT:UNITS is missing; the length unit must be stated") from None
    scale = _unit_scale(unit, f"{where} POINT:UNITS")
    rate = float(c["header"]["points"]["frame_rate"])
    try:
        rate = float(prm["POINT"]["RATE"]["value"][0])
    except (KeyError, IndexError):
        pass
    if not (math.isfinite(rate) and rate > 0):
        raise ValueError(f"{where}: POINT:RATE = {rate!r} must be a positive frame rate in Hz")
    pts = np.asarray(c["data"]["points"], dtype=float)  # (4, m, n)
    n = pts.shape[2]
    m = min(pts.shape[1], len(labels))
    if n < 2 or m < 1:
        raise ValueError(f"{where}: holds {m} markers and {n} frames; need at least 1 marker and 2 frames")
    xyz = np.transpose(pts[:3, :m, :], (2, 1, 0)) * scale
    try:
        res = np.asarray(c["data"]["meta_points"]["residuals"], dtype=float)[0, :m, :].T
        xyz[res < 0] = np.nan
    except (KeyError, IndexError):
        pass
    first = int(c["header"]["points"]["first_frame"])
    t = (first + np.arange(n)) / rate
    return Recording(t, tuple(labels[:m]), xyz, source=str(path))


def _cell_float(s: str, where: str) -> float:
    s = s.strip()
    if s == "" or s.lower() == "nan":
        return math.nan
    try:
        v = float(s)
    except ValueError:
        raise ValueError(f"{where}: {s!r} is not a number") from None
    if not math.isfinite(v):
        raise ValueError(f"{where}: {s!r} is not finite (use an empty cell or nan for a dropout)")
    return v


def read_nexus_csv(path: str | Path, text: str | None = None) -> Recording:
    """Read a Vicon Nexus "Trajectories" CSV export.

    Layout: ``Trajectories`` / rate (Hz) / marker names (``Subject:Label`` at
    every third column from column 3) / ``Frame,Sub Frame,X,Y,Z,...`` /
    units (``mm`` ...) / data rows until a blank line or the next section.
    """
    path = Path(path)
    name = path.name
    text = _read_text(path) if text is None else text
    rows = list(csv.reader(io.StringIO(text)))
    i = 0
    while i < len(rows) and not any(c.strip() for c in rows[i]):
        i += 1

    def need(k: int, what: str) -> list[str]:
        if k >= len(rows):
            raise ValueError(f"recording {name!r} line {k + 1}: file ends where the {what} row was expected")
        return rows[k]

    if not need(i, "'Trajectories'")[0].strip().lower().startswith("trajectories"):
        raise ValueError(f"recording {name!r} line {i + 1}: expected 'Trajectories', found {rows[i][0]!r}")
    rate = _cell_float(need(i + 1, "frame rate")[0], f"recording {name!r} line {i + 2} (frame rate)")
    if not (rate > 0):
        raise ValueError(f"recording {name!r} line {i + 2}: frame rate {rate!r} must be > 0 Hz")
    names_row = need(i + 2, "marker name")
    head = need(i + 3, "'Frame,Sub Frame,X,Y,Z'")
    if len(head) < 5 or head[0].strip().lower() != "frame" or head[1].strip().lower() != "sub frame":
        raise ValueError(f"recording {name!r} line {i + 4}: expected 'Frame,Sub Frame,X,Y,Z,...', "
                         f"found {','.join(head[:5])!r}")
    ncol = len(head)
    while ncol > 2 and not head[ncol - 1].strip():
        ncol -= 1
    if (ncol - 2) % 3 != 0:
        raise ValueError(f"recording {name!r} line {i + 4}: {ncol - 2} coordinate columns is not a multiple of 3")
    labels = []
    for j in range(2, ncol, 3):
        axes = [h.strip().upper() for h in head[j:j + 3]]
        if axes != ["X", "Y", "Z"]:
            raise ValueError(f"recording {name!r} line {i + 4}, columns {j + 1}-{j + 3}: "
                             f"expected X,Y,Z, found {','.join(axes)}")
        raw = names_row[j].strip() if j < len(names_row) else ""
        if not raw:
            raise ValueError(f"recording {name!r} line {i + 3}, column {j + 1}: marker name is empty")
        labels.append(raw.split(":")[-1].strip())
    units_row = need(i + 4, "units")
    unit = next((u for u in units_row[2:ncol] if u.strip()), "")
    if not unit:
        raise ValueError(f"recording {name!r} line {i + 5}: the units row names no length unit")
    scale = _unit_scale(unit, f"recording {name!r} line {i + 5}")
    frames, data = [], []
    for k in range(i + 5, len(rows)):
        row = rows[k]
        if not any(c.strip() for c in row):
            break
        where = f"recording {name!r} line {k + 1}"
        if len(row) < ncol:
            row = row + [""] * (ncol - len(row))
        fr = _cell_float(row[0], f"{where}, field Frame")
        sub = _cell_float(row[1], f"{where}, field Sub Frame")
        if math.isnan(fr):
            raise ValueError(f"{where}, field Frame: a frame number is required")
        frames.append(fr)  # trajectories are sampled at sub frame 0; it is checked, not used
        vals = []
        for j in range(2, ncol):
            lab = labels[(j - 2) // 3]
            ax = "XYZ"[(j - 2) % 3]
            vals.append(_cell_float(row[j], f"{where}, field {lab} {ax}"))
        data.append(vals)
    if len(frames) < 2:
        raise ValueError(f"recording {name!r}: fewer than 2 data rows after the header")
    fr = np.asarray(frames)
    d = np.asarray(data).reshape(len(frames), len(labels), 3) * scale
    # rows where one coordinate is missing count as dropouts for that marker
    d[np.isnan(d).any(axis=2)] = np.nan
    bad = np.flatnonzero(np.diff(fr) <= 0)
    if bad.size:
        k = int(bad[0]) + 1
        raise ValueError(f"recording {name!r} line {i + 6 + k}: frame {fr[k]:g} does not follow frame {fr[k - 1]:g}")
    return Recording((fr - fr[0]) / rate, tuple(labels), d, source=str(path))


def read_long_csv(path: str | Path, text: str | None = None) -> Recording:
    """Read the long CSV form ``time_s,marker,x_mm,y_mm,z_mm`` (header required)."""
    path = Path(path)
    name = path.name
    text = _read_text(path) if text is None else text
    rows = csv.reader(io.StringIO(text))
    header = None
    samples: dict[float, dict[str, tuple[float, float, float]]] = {}
    order: list[str] = []
    for k, row in enumerate(rows, start=1):
        if not any(c.strip() for c in row):
            continue
        if header is None:
            header = [c.strip().lower() for c in row]
            want = ["time_s", "marker", "x_mm", "y_mm", "z_mm"]
            if header[:5] != want:
                raise ValueError(f"recording {name!r} line {k}: header must be {','.join(want)}; "
                                 f"found {','.join(c.strip() for c in row)!r}")
            continue
        where = f"recording {name!r} line {k}"
        if len(row) < 5:
            raise ValueError(f"{where}: {len(row)} fields; expected 5 (time_s,marker,x_mm,y_mm,z_mm)")
        t = _cell_float(row[0], f"{where}, field time_s")
        if math.isnan(t):
            raise ValueError(f"{where}, field time_s: a time is required")
        lab = row[1].strip()
        if not lab:
            raise ValueError(f"{where}, field marker: the marker label is empty")
        xyz = tuple(_cell_float(row[2 + j], f"{where}, field {c}") for j, c in enumerate(("x_mm", "y_mm", "z_mm")))
        if lab not in order:
            order.append(lab)
        per = samples.setdefault(t, {})
        if lab in per:
            raise ValueError(f"{where}: marker {lab!r} appears twice at time {t:g} s")
        per[lab] = xyz  # type: ignore[assignment]
    if header is None:
        raise ValueError(f"recording {name!r}: the file is empty")
    times = np.array(sorted(samples))
    if times.size < 2:
        raise ValueError(f"recording {name!r}: fewer than 2 distinct times")
    pos = np.full((times.size, len(order), 3), np.nan)
    col = {s: j for j, s in enumerate(order)}
    for i, t in enumerate(times):
        for lab, xyz in samples[float(t)].items():
            pos[i, col[lab]] = xyz
    pos[np.isnan(pos).any(axis=2)] = np.nan
    return Recording(times, tuple(order), pos * 1e-3, source=str(path))


# -- writing ------------------------------------------------------------------
def _uniform_rate(rec: Recording) -> float:
    dt = np.diff(rec.times_s)
    if np.ptp(dt) > 1e-6 * dt.mean():
        raise ValueError("this format needs uniformly spaced samples; resample the recording first")
    return float(1.0 / dt.mean())


def write_c3d(rec: Recording, path: str | Path, units: str = "mm") -> Path:
    """Write a C3D file with ezc3d (float, POINT:UNITS = ``units``); dropouts get residual −1."""
    import ezc3d
    import tempfile
    import os

    scale = _unit_scale(units, "write_c3d units")
    rate = _uniform_rate(rec)
    c = ezc3d.c3d()
    c["parameters"]["POINT"]["RATE"]["value"] = [rate]
    c["parameters"]["POINT"]["LABELS"]["value"] = list(rec.labels)
    c["parameters"]["POINT"]["UNITS"]["value"] = [units]
    n, m = rec.n_frames, len(rec.labels)
    pts = np.ones((4, m, n))
    xyz = np.transpose(rec.positions_m, (2, 1, 0)) / scale
    miss = np.isnan(xyz[0])
    pts[:3] = np.where(np.isnan(xyz), 0.0, xyz)
    c["data"]["points"] = pts
    res = np.zeros((1, m, n))
    res[0][miss] = -1.0
    c["data"]["meta_points"] = {"residuals": res, "camera_masks": np.zeros((7, m, n), dtype=bool)}
    path = Path(path)
    fd, tmp = tempfile.mkstemp(suffix=".c3d", dir=path.parent if path.parent.exists() else None)
    os.close(fd)
    try:
        c.write(tmp)
        data = Path(tmp).read_bytes()
    finally:
        os.unlink(tmp)
    return atomic_write_bytes(path, data)


def _fmt_mm(v: float) -> str:
    return "" if math.isnan(v) else f"{v * 1e3:.6f}"


def write_long_csv(rec: Recording, path: str | Path) -> Path:
    """Write ``time_s,marker,x_mm,y_mm,z_mm`` rows; dropouts are left out."""
    out = ["time_s,marker,x_mm,y_mm,z_mm"]
    for i, t in enumerate(rec.times_s):
        for j, lab in enumerate(rec.labels):
            p = rec.positions_m[i, j]
            if np.isnan(p).any():
                continue
            out.append(f"{t:.9f},{lab},{_fmt_mm(p[0])},{_fmt_mm(p[1])},{_fmt_mm(p[2])}")
    return atomic_write_text(path, "\n".join(out) + "\n")


def write_nexus_csv(rec: Recording, path: str | Path, subject: str = "rig") -> Path:
    """Write a Vicon Nexus "Trajectories" CSV (mm; dropouts as empty cells)."""
    rate = _uniform_rate(rec)
    names = ["", ""] + [c for lab in rec.labels for c in (f"{subject}:{lab}", "", "")]
    head = ["Frame", "Sub Frame"] + ["X", "Y", "Z"] * len(rec.labels)
    units = ["", ""] + ["mm"] * (3 * len(rec.labels))
    lines = ["Trajectories", f"{rate:g}", ",".join(names), ",".join(head), ",".join(units)]
    for i in range(rec.n_frames):
        cells = [str(i + 1), "0"] + [_fmt_mm(v) for v in rec.positions_m[i].reshape(-1)]
        lines.append(",".join(cells))
    return atomic_write_text(path, "\n".join(lines) + "\n")
