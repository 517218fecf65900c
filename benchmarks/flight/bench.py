"""Benchmark of the free-flight analysis (issue 19), ratios measured in one run.

On the synthetic recording of benchmarks/flight/synth.py (analytic truth):
* accuracy — max per-cycle error of attitude, J and C3 + C4 against the truth, for the rigid fit of the
  four body markers (default) and the dissertation's eq. 5.13–5.19 steps; ratio of their yaw errors;
* cost — CPU time of the analysis with 30 bootstrap replicates over the time without (ratio), and the
  CPU seconds per recording.

    python benchmarks/flight/bench.py
"""
from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import synth  # noqa: E402
from solvers.kinematics import Recording, parse_rig  # noqa: E402
from solvers.kinematics.flight import analyse_flight  # noqa: E402


def errors(a, truth) -> dict:
    A = truth.mid_upstrokes(0.0, float(a.times_s[-1]))
    idx = [int(np.argmin(np.abs(A - s))) for _, s, _ in a.cycles]
    f = np.array([1 / (A[j + 1] - A[j]) for j in idx])
    om = 2 * math.pi * f.mean()
    e = {"frequency_pct": 100 * np.max(np.abs(a.per_cycle["frequency_hz"] / f - 1))}
    att, jj, cc = [], [], []
    for k, j in enumerate(idx):
        sel = (a.times_s >= A[j]) & (a.times_s < A[j + 1])
        tr = truth.per_sample(a.times_s[sel], om)
        att.append([abs(math.degrees(a.per_cycle[n][k, 0] - tr[n].mean())) for n in ("roll", "pitch", "yaw")])
        jj.append([abs(a.per_cycle[n][k, 0] - tr[n].mean()) / abs(tr["jx"].mean()) for n in ("jx", "jz")])
        for lab, v in tr["c34"].items():
            got = a.per_cycle["c34:" + lab][k]
            cc.append(np.abs(got - [v.mean(), v.min(), v.max()]) / np.abs(v).max())
    att, jj, cc = np.array(att), np.array(jj), np.array(cc)
    e.update({"roll_deg": att[:, 0].max(), "pitch_deg": att[:, 1].max(), "yaw_deg": att[:, 2].max(),
              "J_pct": 100 * jj.max(), "c34_mean_pct": 100 * cc[:, 0].max(),
              "c34_range_pct_p95": 100 * np.percentile(cc[:, 1:], 95)})
    return e


def main() -> None:
    t, labels, P, truth = synth.make("solid", seed=0)
    rec, rig = Recording(t, tuple(labels), P, "synthetic"), parse_rig(synth.rig_dict())
    c0 = time.process_time()
    a0 = analyse_flight(rec, rig, replicates=0)
    c1 = time.process_time()
    a30 = analyse_flight(rec, rig, replicates=30)
    c2 = time.process_time()
    am = analyse_flight(rec, rig, replicates=0, attitude="markers")
    e_svd, e_mk = errors(a0, truth), errors(am, truth)
    print(f"cycles kept: {len(a0.cycles)} in {len(a0.windows)} windows; marker accuracy "
          f"{a0.marker_accuracy_m * 1e3:.3f} mm (truth {synth.NOISE_M * 1e3:.3f})")
    for k in e_svd:
        print(f"  {k:>20}: rigid fit {e_svd[k]:8.4f}   eq. 5.13-5.19 {e_mk[k]:8.4f}")
    print(f"ratio yaw error rigid fit / eq. 5.13-5.19: {e_svd['yaw_deg'] / e_mk['yaw_deg']:.3f}")
    print(f"CPU: {c1 - c0:.2f} s without replicates, {c2 - c1:.2f} s with 30; ratio {(c2 - c1) / (c1 - c0):.1f}")
    print(f"intervals: tip C3+C4 max sd {np.nanmean(a30.sd['c34:RS470'][:, 2]):.4f} m")


if __name__ == "__main__":
    main()
