"""Benchmark suite for the discrepancy search (issue 8 item 5).

Synthetic benchtop recordings (DSNM truth with the concealed effects → kinematics generator: 400 Hz,
0.9 mm noise, 5 % dropouts, starting mid-cycle), each with one or two concealed
effects at realistic sizes, plus controls with nothing concealed and controls with
only mis-set nominal parameters. The diagnosis sees only the recording and the
rig file a user would write (nominal values); the script prints a confusion table
(rows: concealed effect, columns: top finding), the parameter recovery, RMSE
after vs the noise floor, and the time per diagnosis (wall and CPU: the process's
time.process_time, one process) against the time of one DSNM forward run of the
same rig measured in the same run (the ratio: diagnosis cost in model runs).

    python benchmarks/discrepancy.py [--cycles 10] [--quick] [--seed 0]
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from solvers.discrepancy import diagnose  # noqa: E402
from solvers.discrepancy.diagnosis import problem_for  # noqa: E402
from solvers.discrepancy.synthetic import EXAMPLE_CONCEALED, EXAMPLE_MIS_SET, make_case  # noqa: E402

#: (name, concealed effect values (truth), mis-set nominal values, expected effect names)
SUITE = [
    ("control-exact", {}, {}, ()),
    ("control-misset-ks", {}, {"ks_nm_per_rad": 2.05, "phi_sc_rad": math.radians(-3.2)}, ()),
    ("control-misset-ka-beta", {}, {"ka_rel": 2.9, "beta_c_s": 0.0045}, ()),
    ("drag", EXAMPLE_CONCEALED, EXAMPLE_MIS_SET, ("aero_drag",)),           # = the out-of-box example
    ("mass-damping", {"mass_damping_1_s": 3.0}, {}, ("mass_damping",)),
    ("hardening", {"stiffness_cubic_1_rad2": 6.0}, {}, ("stiffness_nonlinearity",)),
    ("neutral-offset", {"neutral_offset_rad": math.radians(1.5)}, {}, ("contact_angle_offset",)),
    ("friction", {"friction_nm": 0.008}, {}, ("joint_friction",)),
    ("clamp", {"clamp_compliance_rad_per_nm": 0.02}, {}, ("clamp_compliance",)),
    ("driver-lag", {"driver_lag_s": 0.0025}, {}, ("driver_lag",)),
    ("camera", {"camera_yaw_rad": math.radians(1.0), "camera_pitch_rad": math.radians(-0.7)}, {},
     ("camera_misalignment",)),
    ("spar-3r", {"spar_flex": 1.0}, {}, ("spar_flexibility",)),
    ("drag+clamp", {"drag_cd": 2.5, "clamp_compliance_rad_per_nm": 0.02}, {}, ("aero_drag", "clamp_compliance")),
    ("camera+friction", {"camera_yaw_rad": math.radians(1.0), "friction_nm": 0.008}, {},
     ("camera_misalignment", "joint_friction")),
]
QUICK = {"control-misset-ks", "drag", "clamp", "camera", "drag+clamp"}

# which truth parameter belongs to which effect (for recovery scoring only)
EFFECT_PARAMS = {
    "aero_drag": ["drag_cd"], "mass_damping": ["mass_damping_1_s"], "stiffness_nonlinearity": ["stiffness_cubic_1_rad2"],
    "contact_angle_offset": ["neutral_offset_rad"], "joint_friction": ["friction_nm"],
    "clamp_compliance": ["clamp_compliance_rad_per_nm"], "driver_lag": ["driver_lag_s"],
    "camera_misalignment": ["camera_yaw_rad", "camera_pitch_rad"], "spar_flexibility": ["spar_flex"],
}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cycles", type=int, default=10)
    ap.add_argument("--quick", action="store_true", help="only a few cases")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--only", default=None, help="comma-separated case names")
    a = ap.parse_args()
    cases = [c for c in SUITE if (not a.quick or c[0] in QUICK) and (a.only is None or c[0] in a.only.split(","))]
    # one DSNM forward run of the benchtop rig (steady cycle, diagnosis settings, warm) as the unit of cost
    c = make_case("unit", {}, {}, n_cycles=a.cycles, seed=1)
    prob = problem_for(c.recording, c.rig)
    prob.predict(dict(prob.nominal))
    t, cp = time.perf_counter(), time.process_time()
    for i in range(5):
        prob.predict({**prob.nominal, "ks_nm_per_rad": 1.7 + 0.01 * (i + 1)})
    t_sim, c_sim = (time.perf_counter() - t) / 5, (time.process_time() - cp) / 5
    rows = []
    for i, (name, conc, mis, expect) in enumerate(cases):
        case = make_case(name, conc, mis, n_cycles=a.cycles, seed=a.seed + 17 * i, dropout=0.05, jitter=0.0)
        t0, c0 = time.perf_counter(), time.process_time()
        d = diagnose(case.recording, case.rig)
        dt, dc = time.perf_counter() - t0, time.process_time() - c0
        found = [f.effect for f in d.findings]
        rec = []
        for f in d.findings:
            for pn in EFFECT_PARAMS.get(f.effect, []):
                truth = conc.get(pn)
                if truth:
                    rec.append(f"{pn} {f.params[pn]['si']:.4g}/{truth:.4g} ({100 * (f.params[pn]['si'] / truth - 1):+.0f} %)")
        ok_top = (not expect and not found) or (bool(expect) and bool(found) and found[0] in expect)
        ok_all = set(found) == set(expect)
        rows.append((name, expect, found, ok_top, ok_all, d.rmse_pct_final / d.noise_floor_pct, rec, dt,
                     d.evaluations, dc))
        print(f"{name:24s} concealed={','.join(expect) or '-':38s} found={','.join(found) or '-':38s} "
              f"top_ok={ok_top!s:5s} all_ok={ok_all!s:5s} rmse/nf={rows[-1][5]:.2f} t={dt:.0f}s cpu={dc:.0f}s "
              f"runs={d.evaluations} {'; '.join(rec)}", flush=True)
    # confusion table: concealed (rows) × top finding (columns)
    labels = sorted({e for r in rows for e in r[1]} | {r[2][0] for r in rows if r[2]} | {"none"})
    conf = {(x, y): 0 for x in labels for y in labels}
    for r in rows:
        truth = r[1] if r[1] else ("none",)
        top = r[2][0] if r[2] else "none"
        for tr in truth[:1] if top not in truth else (top,):
            conf[(tr, top)] += 1
    w = max(len(s) for s in labels) + 2
    print("\nconfusion (rows: concealed effect, first listed; columns: top finding)")
    print(" " * w + "".join(f"{s[:10]:>11s}" for s in labels))
    for x in labels:
        print(f"{x:{w}s}" + "".join(f"{conf[(x, y)]:11d}" for y in labels))
    n = len(rows)
    top_rate = sum(r[3] for r in rows) / n
    all_rate = sum(r[4] for r in rows) / n
    mean_t = sum(r[7] for r in rows) / n
    mean_c = sum(r[9] for r in rows) / n
    print(f"\ntop finding correct: {100 * top_rate:.0f} % of {n}; all effects exactly: {100 * all_rate:.0f} %")
    print(f"mean diagnosis time {mean_t:.1f} s wall, {mean_c:.1f} s CPU = {mean_c / c_sim:.0f} × one DSNM forward "
          f"run ({1e3 * c_sim:.0f} ms CPU, {1e3 * t_sim:.0f} ms wall); {a.cycles}-cycle recordings; "
          f"load average {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
