"""Free-flight analysis of a tethered flight recording (dissertation §5.6.3, §5.7, App. D; SPEC §7).

One entry point, :func:`analyse_flight` (the ``workbench flight`` command and the app's Recordings
tab both call it), built on the eq.-level functions of :mod:`solvers.kinematics.freeflight`:

1. gaps of up to ``max_gap_frames`` filled (PCHIP), positions smoothed (Savitzky–Golay: wing markers
   cubic over ``smooth_frames`` samples, the four body markers quartic over ``BODY_SMOOTH``) — our
   additions, see docs/decisions.md;
2. body attitude and CM per frame from HEAD, NOSE, LSH, RSH (eq. 5.13–5.19);
3. the tether test per frame (eq. 5.12) → free-flight windows (contiguous runs);
4. the driver angle per wing in body axes (shoulder marker → second spar marker, §5.6.3), the two
   wings averaged; cycles split at mid upstroke (phase A) inside each window; per-cycle frequency
   from the period of the zeros, Ω_dr from their mean (eq. 5.24's method);
5. CM velocity by the 5-point derivative (eq. 5.23), advance ratios J_x, J_z (eq. 5.20–5.21);
6. per wing marker: position and inertial velocity in body axes (D.11), α_w, V_w, included angle
   (D.12–D.16, ω_dr = |dφ_Dr/dt|; γ from a trailing-edge marker R/L T<mm> where the rig
   has one, D.14, else 0), C3 + C4 (eq. 5.25–5.26), per cycle mean / min / max;
7. uncertainties: the worst-case bounds of eq. 5.22 / 5.24 for the angles, frequency, CM velocity
   (Table 5.6's 6ε/(10 dt)) and advance ratio, and — for every per-cycle quantity, C3 + C4 included —
   95 % intervals from a parametric bootstrap — the whole pipeline rerun on the recording with
   N(0, ε) noise added to every marker, ε from the body markers' rigid-fit residual; the per-cycle
   bootstrap variances of a quantity are moderated across the recording's cycles (empirical Bayes,
   :func:`moderated_sd`) and the interval is ± the Student-t quantile of their degrees of freedom.

:func:`compare_flights` turns several analyses (configurations) into differences with Welch 95 %
intervals and whether each exceeds its uncertainty.

Frames: inertial I (x along the tether, z down), body O at the reference CM (x nose, y right, z down).
Units: SI inside; the JSON summary gives angles in degrees (keys say so).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from geometry.validate import check_positive
from . import freeflight as ff
from .recording import Recording

__all__ = ["FlightSetup", "FlightAnalysis", "analyse_flight", "compare_flights", "flight_setup",
           "BODY_LABELS"]

BODY_LABELS = ("HEAD", "NOSE", "LSH", "RSH")


@dataclass(frozen=True)
class FlightSetup:
    """What the analysis needs from a ``kind: "free_flight"`` rig (SI)."""

    body: ff.BodyMarkers
    wing: dict[str, tuple[str, float]]        # spar marker -> (side "R"/"L", distance along the spar [m])
    trail: dict[str, str]                     # spar marker -> its trailing-edge marker (D.14's γ)
    driver: dict[str, str]                    # side -> spar marker of the driver line (shoulder → it)
    tether_length_m: float
    half_span_m: float
    shoulder_y_m: float                       # |y| of the shoulder markers (wing root) [m]

    def r_frac(self, label: str) -> float:
        """Span station r of a wing marker as a fraction of R: (|y_shoulder| + d) / R."""
        return (self.shoulder_y_m + self.wing[label][1]) / self.half_span_m


def flight_setup(rig) -> FlightSetup:
    """Check a parsed rig for free-flight analysis; ValueError naming the field otherwise."""
    if getattr(rig, "kind", None) != "free_flight":
        raise ValueError(f"rig kind = {getattr(rig, 'kind', None)!r}: free-flight analysis needs kind "
                         "'free_flight' (benchtop recordings go to `workbench fit`)")
    missing = [k for k in BODY_LABELS if k not in rig.body_markers]
    if missing:
        raise ValueError(f"rig body_markers lacks {missing}: a free-flight rig gives the body-frame position "
                         f"[m] of each of {list(BODY_LABELS)} relative to the reference CM")
    if rig.tether_length_m is None:
        raise ValueError("rig tether_length_m is missing: the free-flight test (eq. 5.12) needs the tether length [m]")
    bm = rig.body_markers
    body = ff.BodyMarkers(*(tuple(bm[k]) for k in BODY_LABELS))
    wing: dict[str, tuple[str, float]] = {}
    trailing: list[tuple[str, str, float]] = []
    for lab, d in rig.markers.items():
        side = lab[:1].upper()
        if side not in ("L", "R") or d <= 0:
            raise ValueError(f"rig markers.{lab}: free-flight wing markers are named L… or R… (left/right "
                             f"leading-edge spar) with a distance > 0 m from the wing root; got {d!r}")
        if lab[1:2].upper() == "T":        # a trailing-edge marker at that span station (App. D, D.14)
            trailing.append((lab, side, float(d)))
        else:
            wing[lab] = (side, float(d))
    trail: dict[str, str] = {}
    for lab, side, d in trailing:
        own = [(abs(dd - d), k) for k, (s, dd) in wing.items() if s == side]
        if not own or min(own)[0] > 0.03:
            raise ValueError(f"rig markers.{lab}: a trailing-edge marker needs a spar marker of its wing within "
                             f"30 mm of its station {d:g} m")
        trail[min(own)[1]] = lab
    driver = {}
    for side in ("R", "L"):
        own = sorted((d, lab) for lab, (s, d) in wing.items() if s == side)
        if not own:
            raise ValueError(f"rig markers: no {'right' if side == 'R' else 'left'}-wing marker ({side}…); both "
                             "wings need spar markers for the driver angle")
        driver[side] = own[1][1] if len(own) > 1 else own[0][1]
    half = rig.half_span_m if rig.half_span_m is not None else 0.518
    return FlightSetup(body, wing, trail, driver, float(rig.tether_length_m), float(half),
                       0.5 * abs(bm["RSH"][1] - bm["LSH"][1]))


# -- preprocessing ---------------------------------------------------------------------------------
def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, stop) index runs where mask is True."""
    m = np.concatenate([[False], np.asarray(mask, bool), [False]])
    d = np.diff(m.astype(int))
    return list(zip(np.flatnonzero(d == 1), np.flatnonzero(d == -1)))


def fill_and_smooth(t: np.ndarray, P: np.ndarray, max_gap_frames: int, smooth_frames: int,
                    order: int = 3) -> np.ndarray:
    """Fill dropout gaps of ≤ max_gap_frames by PCHIP, then Savitzky–Golay (polynomial ``order``, cubic by
    default) over ``smooth_frames`` samples on each finite run.

    P: (n, m, 3) [m] with NaN dropouts; longer gaps stay NaN."""
    from scipy.interpolate import PchipInterpolator
    from scipy.signal import savgol_filter

    out = np.array(P, float)
    n = len(t)
    for j in range(out.shape[1]):
        ok = np.all(np.isfinite(out[:, j]), axis=1)
        if ok.sum() < 4:
            out[:, j] = np.nan
            continue
        if not ok.all():
            f = PchipInterpolator(t[ok], out[ok, j], axis=0, extrapolate=False)
            for a, b in _runs(~ok):
                if b - a <= max_gap_frames and a > 0 and b < n:
                    out[a:b, j] = f(t[a:b])
        if smooth_frames >= 5:
            w = smooth_frames | 1
            for a, b in _runs(np.all(np.isfinite(out[:, j]), axis=1)):
                if b - a >= w:
                    out[a:b, j] = savgol_filter(out[a:b, j], w, order, axis=0)
    return out


#: Savitzky–Golay window (samples, quartic) for the driver rate ω_dr of D.16 (a smooth stroke)
DRIVER_SMOOTH = 41
#: Savitzky–Golay window (samples) and order for the four body markers (attitude, CM; see docs/decisions.md,
#: "Free flight, session 7"): the body is one rigid, heavy part whose motion has no content near the
#: wing markers' stroke transitions, so it takes a longer window than the wings' ``smooth_frames``
BODY_SMOOTH = (41, 4)


def _savgol_runs(y: np.ndarray, w: int, order: int = 4) -> np.ndarray:
    from scipy.signal import savgol_filter

    out = np.array(y, float)
    for a, b in _runs(np.isfinite(out)):
        if b - a >= w:
            out[a:b] = savgol_filter(out[a:b], w, order)
    return out


# -- one pass of the pipeline ------------------------------------------------------------------------
@dataclass(eq=False)
class _Pass:
    att: ff.Attitude
    driver: np.ndarray                 # (n,) averaged driver angle [rad]
    driver_side: dict[str, np.ndarray]
    cm_vel: np.ndarray                 # (n, 3) inertial [m/s]
    wing_O: dict[str, np.ndarray]      # label -> (n, 3) body axes rel. CM [m]
    wing_vO: dict[str, np.ndarray]     # label -> (n, 3) inertial velocity in body axes [m/s]
    driver_rate: np.ndarray            # (n,) dφ_Dr/dt of the more strongly smoothed driver [rad/s]
    positions_m: np.ndarray            # (n, m, 3) the filled and smoothed inertial positions [m]


def _one_pass(t, P, labels, setup: FlightSetup, max_gap, smooth, method) -> _Pass:
    dt = float(np.median(np.diff(t)))
    Q = fill_and_smooth(t, P, max_gap, smooth)
    ix = {lab: i for i, lab in enumerate(labels)}
    if smooth and BODY_SMOOTH[0] > smooth:
        jb = [ix[k] for k in BODY_LABELS]
        Q[:, jb] = fill_and_smooth(t, P[:, jb], max_gap, *BODY_SMOOTH)
    h, no, ls, rs = (Q[:, ix[k]] for k in BODY_LABELS)
    with np.errstate(invalid="ignore"):
        if method == "svd":
            att = ff.attitude_svd(np.stack([h, no, ls, rs], 1), setup.body)
        else:
            att = ff.attitude_from_markers(h, no, ls, rs, setup.body)
    R = att.dcm
    cm = att.cm_m
    to_body = lambda p: np.einsum("nij,nj->ni", R, p - cm)  # noqa: E731   D.11
    sh = {"R": to_body(rs), "L": to_body(ls)}
    dside = {}
    for side, lab in setup.driver.items():
        d = to_body(Q[:, ix[lab]]) - sh[side]
        dside[side] = np.arctan2(d[:, 2], d[:, 1] if side == "R" else -d[:, 1])
    drv = 0.5 * (dside["R"] + dside["L"])
    drv_rate = ff.five_point_derivative(_savgol_runs(drv, DRIVER_SMOOTH), dt)
    cm_vel = ff.five_point_derivative(cm, dt)
    wO, wv = {}, {}
    for lab in setup.wing:
        p = Q[:, ix[lab]]
        wO[lab] = to_body(p)
        wv[lab] = np.einsum("nij,nj->ni", R, ff.five_point_derivative(p, dt))
    for lab in setup.trail.values():
        wO[lab] = to_body(Q[:, ix[lab]])
    return _Pass(att, drv, dside, cm_vel, wO, wv, drv_rate, Q)


def _cycles_in_windows(t, drv, windows) -> list[tuple[int, float, float]]:
    """(window index, start, end) of every whole cycle (mid upstroke to mid upstroke) inside a window."""
    from .cycles import mid_upstroke_crossings

    out = []
    for w, (a, b) in enumerate(windows):
        tt, yy = t[a:b], drv[a:b]
        if np.isfinite(yy).sum() < 16:
            continue
        try:
            c = mid_upstroke_crossings(tt, yy)
        except ValueError:
            continue
        for s, e in zip(c[:-1], c[1:]):
            out.append((w, float(s), float(e)))
    return out


def _c34(ps: _Pass, setup: FlightSetup, omega: float, dt: float) -> dict[str, np.ndarray]:
    """C3 + C4 per frame per wing marker (eq. 5.25–5.26 with D.11–D.16)."""
    vO = np.einsum("nij,nj->ni", ps.att.dcm, ps.cm_vel)
    jx = vO[:, 0] / (setup.half_span_m * omega)
    wdr = np.abs(ps.driver_rate)
    out = {}
    for lab in setup.wing:
        r = setup.r_frac(lab)
        with np.errstate(all="ignore"):
            tr = setup.trail.get(lab)
            be = ff.blade_element_angles(ps.wing_O[lab], ps.wing_vO[lab], vO[:, 0], r, setup.half_span_m, wdr,
                                         r_trail_O=None if tr is None else ps.wing_O[tr])
            c3, c4 = ff.pitch_agility_terms(ps.wing_O[lab][:, 0], ps.wing_O[lab][:, 2], be["gamma_rad"], r, jx,
                                            be["alpha_rad"], be["included_rad"])
        out[lab] = c3 + c4
    return out


def _cycle_stats(t, y, cycles, min_cover=0.8) -> np.ndarray:
    """(n_cycles, 3) mean, min, max of y over each cycle's samples; NaN when < min_cover are finite."""
    out = np.full((len(cycles), 3), np.nan)
    for k, (_, s, e) in enumerate(cycles):
        sel = (t >= s) & (t < e)
        v = y[sel]
        if sel.sum() == 0 or np.isfinite(v).mean() < min_cover:
            continue
        out[k] = (np.nanmean(v), np.nanmin(v), np.nanmax(v))
    return out


def _quantities(t, ps: _Pass, setup, cycles, dt):
    """Per-cycle quantities of one pass: dict name -> (n_cycles,) or (n_cycles, 3) arrays; and Ω."""
    periods = np.array([e - s for _, s, e in cycles])
    freq = 1.0 / periods
    omega = 2 * math.pi * float(np.mean(freq))
    vO = np.einsum("nij,nj->ni", ps.att.dcm, ps.cm_vel)
    q = {"frequency_hz": freq,
         "roll": _cycle_stats(t, ps.att.roll_rad, cycles), "pitch": _cycle_stats(t, ps.att.pitch_rad, cycles),
         "yaw": _cycle_stats(t, ps.att.yaw_rad, cycles),
         "jx": _cycle_stats(t, vO[:, 0] / (setup.half_span_m * omega), cycles),
         "jz": _cycle_stats(t, vO[:, 2] / (setup.half_span_m * omega), cycles)}
    for k in range(3):
        q[f"cm_vel_{'xyz'[k]}"] = _cycle_stats(t, ps.cm_vel[:, k], cycles)[:, 0]
    c34 = _c34(ps, setup, omega, dt)
    for lab, y in c34.items():
        q["c34:" + lab] = _cycle_stats(t, y, cycles)
    return q, omega, c34


# -- the analysis -----------------------------------------------------------------------------------
@dataclass(eq=False)
class FlightAnalysis:
    """Result of :func:`analyse_flight`. Arrays per frame are for plots (the app); :meth:`summary` is the JSON."""

    name: str
    times_s: np.ndarray
    labels: tuple[str, ...]
    positions_m: np.ndarray               # smoothed/filled inertial positions (n, m, 3)
    free: np.ndarray                      # (n,) tether test per frame
    windows: list[tuple[float, float]]    # free-flight windows [s]
    cycles: list[tuple[int, float, float]]
    attitude: ff.Attitude
    driver_rad: np.ndarray
    jx: np.ndarray
    jz: np.ndarray
    c34: dict[str, np.ndarray]            # per frame per wing marker [m]
    per_cycle: dict[str, np.ndarray]
    sd: dict[str, np.ndarray]             # moderated bootstrap standard deviations, same shapes
    omega_rad_s: float
    marker_accuracy_m: float
    worst_case: dict
    warnings: list[str] = field(default_factory=list)
    setup: FlightSetup | None = None
    dof: dict[str, np.ndarray] = field(default_factory=dict)   # degrees of freedom of sd (per column)

    def half_width(self, key: str, level: float = 0.95) -> np.ndarray:
        """Half-width of the reported interval of ``per_cycle[key]``: Student-t quantile with the moderated
        bootstrap variance's degrees of freedom (``dof[key]``) times ``sd[key]``; NaN without replicates."""
        from scipy.stats import t as student
        dof = self.dof.get(key, np.nan) if self.dof else np.nan
        q = student.ppf(0.5 + level / 2, np.where(np.isfinite(dof), dof, 1.0))
        return np.where(np.isfinite(dof), q, np.nan) * np.asarray(self.sd[key], float)

    def interval(self, key: str, level: float = 0.95) -> tuple[np.ndarray, np.ndarray]:
        """The reported ``level`` interval (lower, upper) of ``per_cycle[key]`` (see :meth:`half_width`)."""
        v, h = self.per_cycle[key], self.half_width(key, level)
        return v - h, v + h

    def summary(self, series: bool = False) -> dict:
        deg = math.degrees
        cyc = []
        for k, (w, s, e) in enumerate(self.cycles):
            d = {"window": w, "start_s": s, "end_s": e,
                 "frequency_hz": self.per_cycle["frequency_hz"][k], "frequency_sd_hz": self.sd["frequency_hz"][k],
                 "frequency_ci95_hz": list(np.array(self.interval("frequency_hz"))[:, k])}
            for name in ("roll", "pitch", "yaw"):
                v, h = self.per_cycle[name][k], self.half_width(name)[k]
                d[f"{name}_deg"] = {"mean": deg(v[0]), "min": deg(v[1]), "max": deg(v[2]),
                                    "ci95_mean": [deg(v[0] - h[0]), deg(v[0] + h[0])]}
            for name in ("jx", "jz"):
                v, h = self.per_cycle[name][k], self.half_width(name)[k]
                d[name] = {"mean": v[0], "min": v[1], "max": v[2], "ci95_mean": [v[0] - h[0], v[0] + h[0]]}
            d["cm_velocity_m_s"] = [self.per_cycle[f"cm_vel_{a}"][k] for a in "xyz"]
            sel = (self.times_s >= s) & (self.times_s < e)
            d["cm_start_m"] = self.attitude.cm_m[np.argmax(sel)]
            d["cm_end_m"] = self.attitude.cm_m[len(sel) - 1 - np.argmax(sel[::-1])]
            c = {}
            for lab in (self.setup.wing if self.setup else ()):
                v, h = self.per_cycle["c34:" + lab][k], self.half_width("c34:" + lab)[k]
                c[lab] = {st: v[i] for i, st in enumerate(("mean", "min", "max"))}
                c[lab]["ci95"] = {st: [v[i] - h[i], v[i] + h[i]]
                                  for i, st in enumerate(("mean", "min", "max"))}
            d["c3_plus_c4_m"] = c
            cyc.append(d)
        out = {"name": self.name, "frames": len(self.times_s), "sample_rate_hz": 1 / float(np.median(np.diff(self.times_s))),
               "windows": [{"start_s": a, "end_s": b, "cycles": sum(1 for c in self.cycles if c[0] == i)}
                           for i, (a, b) in enumerate(self.windows)],
               "free_fraction": float(np.mean(self.free)),
               "cycles": cyc, "frequency_hz": self.omega_rad_s / (2 * math.pi),
               "omega_dr_rad_s": self.omega_rad_s, "marker_accuracy_mm": self.marker_accuracy_m * 1e3,
               "uncertainty_worst_case": self.worst_case, "summary": self.config_summary(),
               "warnings": list(self.warnings)}
        if series:
            out["series"] = {"time_s": self.times_s, "free": self.free,
                             "roll_deg": np.degrees(self.attitude.roll_rad),
                             "pitch_deg": np.degrees(self.attitude.pitch_rad),
                             "yaw_deg": np.degrees(self.attitude.yaw_rad), "cm_m": self.attitude.cm_m,
                             "jx": self.jx, "jz": self.jz, "driver_deg": np.degrees(self.driver_rad),
                             "c3_plus_c4_m": self.c34}
        return out

    def config_summary(self) -> dict:
        """Per-configuration means over cycles with t-based 95 % intervals (cycle-to-cycle scatter)."""
        return {key: _mean_ci(vals) for key, vals in self.cycle_values().items()}

    def cycle_values(self) -> dict[str, np.ndarray]:
        """The per-cycle scalars compared between configurations (angles in degrees)."""
        pc = self.per_cycle
        v = {"frequency_hz": pc["frequency_hz"], "roll_deg": np.degrees(pc["roll"][:, 0]),
             "pitch_deg": np.degrees(pc["pitch"][:, 0]), "yaw_deg": np.degrees(pc["yaw"][:, 0]),
             "jx": pc["jx"][:, 0], "jz": pc["jz"][:, 0]}
        for key in pc:
            if key.startswith("c34:"):
                for i, st in enumerate(("mean", "min", "max")):
                    v[f"c3_plus_c4_m:{key[4:]}:{st}"] = pc[key][:, i]
        return v


def _tq(df: float) -> float:
    from scipy.stats import t as student
    return float(student.ppf(0.975, df))


def _mean_ci(x) -> dict:
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    n = x.size
    if n == 0:
        return {"mean": None, "sd": None, "n": 0, "ci95": None}
    m = float(x.mean())
    if n < 2:
        return {"mean": m, "sd": None, "n": 1, "ci95": None}
    s = float(x.std(ddof=1))
    h = _tq(n - 1) * s / math.sqrt(n)
    return {"mean": m, "sd": s, "n": n, "ci95": [m - h, m + h]}


def moderated_sd(s: np.ndarray, d: int) -> tuple[np.ndarray, np.ndarray]:
    """Per-cycle bootstrap sd moderated across the cycles of one recording (empirical Bayes, Smyth 2004).

    ``s`` (n_cycles,) or (n_cycles, k): bootstrap sd per cycle, each with ``d`` = replicates − 1 degrees of
    freedom. Each column's log variances are taken as scaled χ²_d around a common prior s0² with d0
    degrees of freedom; d0 is found by moments (var log s² = ψ′(d/2) + ψ′(d0/2)) and capped at the
    pooled information (n_cycles − 1)·d (no spread beyond the Monte Carlo noise: full pooling). Returns
    s̃ = √((d0 s0² + d s²)/(d0 + d)) and its degrees of freedom d0 + d per column (Student-t quantile).
    Columns with < 3 usable cycles are returned as they are, with d degrees of freedom.
    """
    from scipy.optimize import brentq
    from scipy.special import digamma, polygamma

    s = np.asarray(s, float)
    flat = s.reshape(len(s), -1)
    out, dof = flat.copy(), np.full(flat.shape[1], float(d))
    for c in range(flat.shape[1]):
        x = flat[:, c]
        ok = np.isfinite(x) & (x > 0)
        K = int(ok.sum())
        if K < 3:
            continue
        e = np.log(x[ok] ** 2) - digamma(d / 2) + math.log(d / 2)
        v = float(np.var(e, ddof=1)) - float(polygamma(1, d / 2))
        cap = (K - 1) * d
        if v <= float(polygamma(1, cap / 2)):
            d0 = float(cap)
        else:
            d0 = 2 * brentq(lambda y: float(polygamma(1, y)) - v, 1e-8, cap / 2)
        s02 = math.exp(float(e.mean()) + float(digamma(d0 / 2)) - math.log(d0 / 2))
        out[:, c] = np.sqrt((d0 * s02 + d * x**2) / (d0 + d))
        dof[c] = d0 + d
    return out.reshape(s.shape), dof.reshape(s.shape[1:])


def estimate_marker_accuracy(P_body: np.ndarray, body: ff.BodyMarkers) -> float:
    """Marker noise ε [m] (per axis) from the body markers' rigid-fit residual: Σ|res|² / (3·4 − 6) per frame."""
    s = ff.attitude_svd(P_body, body)
    ref = body.array()
    pred = s.cm_m[:, None, :] + np.einsum("nji,kj->nki", s.dcm, ref)
    ss = np.nansum((np.asarray(P_body) - pred) ** 2, axis=(1, 2))
    ok = np.all(np.isfinite(P_body), axis=(1, 2))
    if ok.sum() < 10:
        raise ValueError("body markers: fewer than 10 frames with all of HEAD, NOSE, LSH, RSH; cannot "
                         "estimate the marker accuracy (give marker_accuracy_m)")
    return float(math.sqrt(np.mean(ss[ok]) / 6.0))


def analyse_flight(rec: Recording, rig, *, replicates: int = 30, seed: int = 0,
                   marker_accuracy_m: float | None = None, max_gap_frames: int = 12, smooth_frames: int = 15,
                   attitude: str = "svd", name: str | None = None, progress: Callable[[float, str], None] | None = None) -> FlightAnalysis:
    """Free-flight analysis of one recording (see the module docstring). ValueError on bad input,
    naming what is missing (a marker, a window, the free flight itself)."""
    setup = flight_setup(rig)
    if rig.label_map:
        rec = rec.relabel(rig.label_map)
    need = list(BODY_LABELS) + list(setup.wing) + list(setup.trail.values())
    absent = [lab for lab in need if lab not in rec.labels]
    if absent:
        raise ValueError(f"recording {rec.source or ''!s}: markers {absent} named by the rig are not in the "
                         f"recording (it has {list(rec.labels)})")
    if int(replicates) < 0 or int(replicates) != replicates:
        raise ValueError(f"replicates = {replicates!r}; expected an integer ≥ 0")
    max_gap = int(check_positive("max_gap_frames", max_gap_frames, allow_zero=True))
    smooth = int(smooth_frames)
    if smooth != 0 and (smooth < 5 or smooth % 2 == 0):
        raise ValueError(f"smooth_frames = {smooth_frames!r}; expected 0 (no smoothing) or an odd integer ≥ 5")
    if attitude not in ("svd", "markers"):
        raise ValueError(f"attitude = {attitude!r}; expected 'svd' (rigid fit of the four body markers) or "
                         "'markers' (the dissertation's eq. 5.13–5.19 steps)")
    rec = rec.select(need)
    t = rec.times_s
    dt = float(np.median(np.diff(t)))
    P = rec.positions_m
    say = progress or (lambda f, s: None)
    warnings: list[str] = []

    # the tether test on the (gap-filled, unsmoothed) head
    head = fill_and_smooth(t, P[:, :1], max_gap, 0)[:, 0]
    free = ff.free_flight_mask(head, setup.tether_length_m)
    for a, b in _runs(~np.isfinite(head[:, 2])):
        if t[b - 1] - t[a] >= 0.1:
            warnings.append(f"marker HEAD missing {t[a]:.3f}–{t[b - 1]:.3f} s: the tether test (eq. 5.12) cannot "
                            "run there, so no free-flight window is found in that span")
    windows_idx = [(a, b) for a, b in _runs(free) if b - a >= 5]
    if not windows_idx:
        fin = np.isfinite(head[:, 2])
        if not fin.any():
            raise ValueError("no free-flight window: marker HEAD is missing in every frame, so the tether test "
                             "(eq. 5.12) cannot run")
        r = np.sqrt(head[fin, 1] ** 2 + (setup.tether_length_m + head[fin, 2]) ** 2)
        raise ValueError(f"no free-flight window: the tether test (eq. 5.12, tether_length_m = "
                         f"{setup.tether_length_m:g} m) never passes — the head's distance from the tether stays "
                         f"≥ {r.min():.3f} m (free flight needs < {setup.tether_length_m:g} m)"
                         + "".join("; " + w for w in warnings))
    windows = [(float(t[a]), float(t[b - 1])) for a, b in windows_idx]

    # a marker missing for a whole window
    usable = []
    for w, (a, b) in enumerate(windows_idx):
        gone = [lab for lab in need if not np.isfinite(P[a:b, rec.index(lab)]).any()]
        body_gone = [g for g in gone if g in BODY_LABELS]
        drv_gone = [g for g in gone if g in setup.driver.values()]
        if body_gone or drv_gone:
            warnings.append(f"free-flight window {w} ({t[a]:.3f}–{t[b - 1]:.3f} s) dropped: marker(s) "
                            f"{body_gone + drv_gone} missing for the whole window "
                            f"({'body attitude' if body_gone else 'driver angle'} needs them)")
            continue
        lead_of = {v: k for k, v in setup.trail.items()}
        for g in gone:
            whose = f"the C3 + C4 of {lead_of[g]}" if g in lead_of else "its C3 + C4"
            warnings.append(f"free-flight window {w} ({t[a]:.3f}–{t[b - 1]:.3f} s): wing marker {g} missing for "
                            f"the whole window; {whose} there is not computed")
        usable.append(w)
    if not usable:
        raise ValueError("no usable free-flight window: " + "; ".join(warnings))

    eps = marker_accuracy_m
    if eps is None:
        eps = estimate_marker_accuracy(P[:, :4], setup.body)
    eps = check_positive("marker_accuracy_m", eps, "m", allow_zero=True)

    say(0.0, "flight: attitude, driver, cycles")
    base = _one_pass(t, P, rec.labels, setup, max_gap, smooth, attitude)
    cycles = [c for c in _cycles_in_windows(t, base.driver, windows_idx) if c[0] in usable]
    if not cycles:
        raise ValueError(f"no whole flapping cycle inside the free-flight windows {windows}: the driver angle "
                         f"({setup.driver['R']}/{setup.driver['L']} from the shoulders) crosses mid upstroke "
                         "fewer than twice in every window")
    q, omega, c34 = _quantities(t, base, setup, cycles, dt)
    vO = np.einsum("nij,nj->ni", base.att.dcm, base.cm_vel)

    # parametric bootstrap: rerun with added marker noise (same windows; cycles matched by start)
    reps = {k: [] for k in q}
    rng = np.random.default_rng(seed)
    starts = np.array([s for _, s, _ in cycles])
    for i in range(int(replicates)):
        if i % 5 == 0:
            say(i / replicates, f"flight: uncertainty replicate {i + 1}/{replicates}")
        Pi = P + eps * rng.standard_normal(P.shape)
        ps = _one_pass(t, Pi, rec.labels, setup, max_gap, smooth, attitude)
        ci = _cycles_in_windows(t, ps.driver, [windows_idx[w] for w in usable])
        ci = [(usable[w], s, e) for w, s, e in ci]
        matched = []
        for (w, s, e) in cycles:
            if not ci:
                matched.append((w, s, e))
                continue
            j = int(np.argmin([abs(c[1] - s) for c in ci]))
            c = ci[j]
            matched.append(c if abs(c[1] - s) < 0.25 * (e - s) and abs(c[2] - e) < 0.25 * (e - s) else (w, s, e))
        qi, _, _ = _quantities(t, ps, setup, matched, dt)
        for k in q:
            reps[k].append(qi[k])
    sd, dof = {}, {}
    for k, v in reps.items():
        if len(v) > 1:
            sd[k], dof[k] = moderated_sd(np.nanstd(np.array(v), axis=0, ddof=1), len(v) - 1)
        else:
            sd[k], dof[k] = np.full_like(q[k], np.nan), np.full(np.shape(q[k])[1:], np.nan)

    say(1.0, "flight: done")
    # worst-case uncertainties (eq. 5.22, 5.24; Table 5.6's velocity bound from eq. 5.23)
    ref = setup.body.array()
    stroke = float(np.nanmean([np.nanmax(base.driver[(t >= s) & (t < e)]) - np.nanmin(base.driver[(t >= s) & (t < e)])
                               for _, s, e in cycles]))
    T = float(np.mean([e - s for _, s, e in cycles]))
    drv_len = float(np.mean([setup.wing[setup.driver[s]][1] for s in "RL"]))
    eps_drv = ff.angle_uncertainty(eps, drv_len)
    fu = ff.frequency_uncertainty(eps_drv, stroke, T)
    e_v = 6 * eps / (10 * dt)
    u_mean = float(np.nanmean(vO[:, 0][free]))
    e_om = fu["omega_uncertainty_rad_s"]
    e_j = (u_mean + e_v) / (setup.half_span_m * (omega - e_om)) - u_mean / (setup.half_span_m * omega)
    worst = {"marker_accuracy_mm": eps * 1e3,
             "yaw_deg": math.degrees(ff.angle_uncertainty(eps, float(np.linalg.norm(ref[1] - ref[0])))),
             "pitch_deg": math.degrees(ff.angle_uncertainty(eps, float(np.linalg.norm(ref[1] - ref[0])))),
             "roll_deg": math.degrees(ff.angle_uncertainty(eps, float(np.linalg.norm(ref[3] - ref[2])))),
             "driver_deg": math.degrees(eps_drv), "cm_velocity_m_s": e_v,
             "omega_dr_rad_s": e_om, "frequency_hz": fu["frequency_uncertainty_hz"],
             "advance_ratio": e_j, "stroke_deg": math.degrees(stroke)}
    return FlightAnalysis(name=name or rec.source or "recording", times_s=t, labels=rec.labels,
                          positions_m=base.positions_m, free=free, windows=windows,
                          cycles=cycles, attitude=base.att, driver_rad=base.driver,
                          jx=vO[:, 0] / (setup.half_span_m * omega), jz=vO[:, 2] / (setup.half_span_m * omega),
                          c34=c34, per_cycle=q, sd=sd, omega_rad_s=omega, marker_accuracy_m=eps, worst_case=worst,
                          warnings=warnings, setup=setup, dof=dof)


def compare_flights(analyses: Sequence[FlightAnalysis], names: Sequence[str] | None = None) -> dict:
    """Differences between configurations (each against the first): per quantity the difference of the
    per-cycle means, its Welch 95 % interval, and whether it exceeds its uncertainty (the interval
    excludes 0; also against the worst-case bound of eq. 5.22/5.24 where one applies)."""
    if len(analyses) < 2:
        raise ValueError(f"compare_flights needs ≥ 2 analyses, got {len(analyses)}")
    names = list(names) if names is not None else [a.name for a in analyses]
    base = analyses[0].cycle_values()
    out = []
    wc_key = {"roll_deg": "roll_deg", "yaw_deg": "yaw_deg", "pitch_deg": "pitch_deg", "jx": "advance_ratio",
              "jz": "advance_ratio", "frequency_hz": "frequency_hz"}
    for a, nm in zip(analyses[1:], names[1:]):
        other = a.cycle_values()
        diffs = {}
        for key in base:
            if key not in other:
                continue
            x, y = np.asarray(base[key], float), np.asarray(other[key], float)
            x, y = x[np.isfinite(x)], y[np.isfinite(y)]
            if x.size < 2 or y.size < 2:
                diffs[key] = {"difference": None, "ci95": None, "exceeds_uncertainty": None,
                              "note": "fewer than 2 cycles in a configuration"}
                continue
            d = float(y.mean() - x.mean())
            va, vb = x.var(ddof=1) / x.size, y.var(ddof=1) / y.size
            se = math.sqrt(va + vb)
            df = (va + vb) ** 2 / (va**2 / (x.size - 1) + vb**2 / (y.size - 1)) if se > 0 else x.size + y.size - 2
            h = _tq(df) * se
            wc = None
            if key in wc_key:
                wc = max(analyses[0].worst_case[wc_key[key]], a.worst_case[wc_key[key]]) / math.sqrt(
                    min(x.size, y.size))
            diffs[key] = {"difference": d, "ci95": [d - h, d + h], "exceeds_uncertainty": bool(abs(d) > h),
                          "n": [int(x.size), int(y.size)]}
            if wc is not None:
                diffs[key]["exceeds_worst_case"] = bool(abs(d) > wc)
        out.append({"reference": names[0], "configuration": nm, "differences": diffs})
    return {"configurations": names, "comparisons": out}


def flight_report(recordings: Sequence[Recording], rigs: Sequence, names: Sequence[str] | None = None,
                  series: bool = False, **kw) -> tuple[list[FlightAnalysis], dict]:
    """The one entry point of ``workbench flight`` and the app: analyse each recording with its rig
    (one rig for all, or one per recording), and compare them when there are several.

    Returns the analyses and the JSON dict ``{"recordings": [summary, ...], "comparison": ... | None}``."""
    recordings, rigs = list(recordings), list(rigs)
    if not recordings:
        raise ValueError("recordings: at least one recording is needed")
    if len(rigs) == 1:
        rigs = rigs * len(recordings)
    if len(rigs) != len(recordings):
        raise ValueError(f"rig: give one rig for all recordings or one per recording; got {len(rigs)} rigs for "
                         f"{len(recordings)} recordings")
    names = list(names) if names else [r.source or f"recording {i + 1}" for i, r in enumerate(recordings)]
    if len(names) != len(recordings):
        raise ValueError(f"names: {len(names)} names for {len(recordings)} recordings")
    out = [analyse_flight(r, g, name=n, **kw) for r, g, n in zip(recordings, rigs, names)]
    rep = {"recordings": [a.summary(series=series) for a in out],
           "comparison": compare_flights(out, names) if len(out) > 1 else None}
    return out, rep
