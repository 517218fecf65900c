"""Coverage of the free-flight analysis's 95 % intervals and its C3 + C4 errors over many noise seeds (issue 19).

The acceptance test (tests/test_flight.py) uses 4 seeds (48 cycles); a coverage rate near 0.9–0.95 needs
more cycles to be read to a few per cent, so this script repeats the test's comparison with the analytic
truth of synth.py on seeds ``first..last`` (default 0..19, 12 cycles each) and prints, per quantity,

* coverage of the reported intervals (``FlightAnalysis.interval``) over all seeds, over the test's seeds
  0–3, and the lowest per-seed rate;
* the per-cycle error's RMS over the mean reported sd (≈ 1 when the sd is right) and the kurtosis of the
  z-scores error / sd (3 for a Gaussian);
* C3 + C4 per cycle and wing marker (mean, min, max): largest error and the share within 5 %, relative to
  the cycle's largest |C3 + C4| (the test's measure), and the coverage of its intervals.

    python benchmarks/flight/coverage.py [first last [replicates]]

Cost: about 3 CPU s per seed with 30 replicates.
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

SCALARS = ("frequency_hz", "roll", "pitch", "yaw", "jx", "jz")


def collect(seed: int, replicates: int) -> list[dict]:
    """Per analysed cycle: {quantity: (error, sd, half-width)}; C3 + C4 entries also carry the scale."""
    t, labels, P, truth = synth.make("solid", seed=seed)
    a = analyse_flight(Recording(t, tuple(labels), P, f"solid-{seed}"), parse_rig(synth.rig_dict()),
                       replicates=replicates, seed=seed + 100)
    A = truth.mid_upstrokes(0.0, float(t[-1]))
    idx = [int(np.argmin(np.abs(A - c[1]))) for c in a.cycles]
    f = np.array([1 / (A[j + 1] - A[j]) for j in idx])
    om = 2 * math.pi * f.mean()
    hw = {k: a.half_width(k) for k in a.per_cycle}
    rows = []
    for k, j in enumerate(idx):
        sel = (t >= A[j]) & (t < A[j + 1])
        tr = truth.per_sample(t[sel], om)
        r = {"seed": seed, "frequency_hz": (a.per_cycle["frequency_hz"][k] - f[k], a.sd["frequency_hz"][k],
                                            hw["frequency_hz"][k])}
        for n in SCALARS[1:]:
            r[n] = (a.per_cycle[n][k, 0] - tr[n].mean(), a.sd[n][k, 0], hw[n][k, 0])
        for lab, v in tr["c34"].items():
            want = np.array([v.mean(), v.min(), v.max()])
            r["c34:" + lab] = (a.per_cycle["c34:" + lab][k] - want, a.sd["c34:" + lab][k], hw["c34:" + lab][k],
                               np.abs(v).max())
        rows.append(r)
    return rows


def report(rows: list[dict], test_seeds=(0, 1, 2, 3)) -> None:
    seeds = sorted({r["seed"] for r in rows})
    seed_of = np.array([r["seed"] for r in rows])
    in_test = np.isin(seed_of, test_seeds)
    print(f"{len(rows)} cycles from {len(seeds)} seeds")
    print(f"{'quantity':>14} {'coverage':>9} {'test seeds':>11} {'worst seed':>11} {'rms err/sd':>11} {'z kurtosis':>11}")
    for n in SCALARS:
        e, sd, h = (np.array([r[n][i] for r in rows]) for i in range(3))
        cov = np.abs(e) <= h
        worst = min(cov[seed_of == s].mean() for s in seeds)
        z = e / sd
        print(f"{n:>14} {cov.mean():9.3f} {cov[in_test].mean() if in_test.any() else float('nan'):11.3f} "
              f"{worst:11.3f} {math.sqrt(np.mean(e**2) / np.mean(sd**2)):11.3f} {np.mean(z**4) / np.mean(z**2)**2:11.2f}")
    labs = [k for k in rows[0] if k.startswith("c34:")]
    E = np.array([[np.abs(r[lab][0]) / r[lab][3] for lab in labs] for r in rows])          # (cycles, markers, 3)
    C = np.array([[np.abs(r[lab][0]) <= r[lab][2] for lab in labs] for r in rows])
    for i, st in enumerate(("mean", "min", "max")):
        print(f"C3+C4 {st:>4}: max error {100 * E[:, :, i].max():5.2f} %, within 5 % {np.mean(E[:, :, i] < 0.05):.4f} "
              f"({int(np.sum(E[:, :, i] >= 0.05))} of {E[:, :, i].size}); coverage {C[:, :, i].mean():.3f} "
              f"(test seeds {C[in_test][:, :, i].mean() if in_test.any() else float('nan'):.3f}, "
              f"worst marker {C[:, :, i].mean(0).min():.3f})")


def main() -> None:
    first, last = (int(sys.argv[1]), int(sys.argv[2])) if len(sys.argv) > 2 else (0, 19)
    reps = int(sys.argv[3]) if len(sys.argv) > 3 else 30
    c0 = time.process_time()
    rows = [r for s in range(first, last + 1) for r in collect(s, reps)]
    report(rows)
    print(f"CPU {time.process_time() - c0:.0f} s for {last - first + 1} seeds × {reps} replicates")


if __name__ == "__main__":
    main()
