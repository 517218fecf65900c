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
    python benchmarks/discrepancy.py --speed [--case drag-ccm] [--budget 900] [--lsoda] [--profile]

``--speed`` (issue 16 deliverable 7): the cost of one diagnosis of a blind-suite recording
(benchmarks/blind/data: 25 cycles, 20 markers, 400 Hz, the 3R baseline) — first one warm DSNM run
of its model on the compiled BDF (the diagnosis' DSNM_SIM, method "auto") against LSODA (what the
diagnosis integrated with before), measured in the same run (the ratio), then the whole diagnosis
on the compiled BDF (CPU, DSNM runs, the share spent integrating) under a CPU budget, against the
120 s target; ``--lsoda`` also runs the whole diagnosis on LSODA (the ratio of the two);
``--profile`` prints the top of a cProfile of it.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from solvers.identify import diagnose  # noqa: E402
from solvers.identify.diagnosis import problem_for  # noqa: E402
from solvers.identify.cases import EXAMPLE_CONCEALED, EXAMPLE_MIS_SET, make_case  # noqa: E402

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
    # the spar's flexibility is baseline now (issue 16): a mis-set modulus is a control, not an effect
    ("control-misset-es", {}, {"spar_es_rel": 0.85}, ()),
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
    "camera_misalignment": ["camera_yaw_rad", "camera_pitch_rad"],
    "law@CCM:contact_damping": ["law@CCM:contact_damping.c0"],
}

#: contact cases (issue 16 deliverable 6): the CCM reaches self-contact every cycle; a contact-law change
#: is concealed (a structural candidate), the contact parameters (ka, φsc) are re-tuned as nominal
#: (the rig's φsc −2.5°: the CSA-40 at 28° amplitude swings to −4.3°, so it is in contact ~2° deep)
CONTACT_NOMINAL = {"phi_sc_rad": math.radians(-2.5)}
CONTACT = [
    ("contact-damping", {"law@CCM:contact_damping.c0": 0.02}, {"ka_rel": 3.3}, ("law@CCM:contact_damping",)),
    ("contact-control", {}, {"ka_rel": 3.3, "phi_sc_rad": math.radians(-2.2)}, ()),
]
CONTACT_NAMES = {c[0] for c in CONTACT}


def speed(case_name: str, budget_s: float, lsoda: bool, profile: bool) -> int:
    """The ``--speed`` benchmark (module docstring)."""
    import cProfile
    import pstats
    from pathlib import Path

    from solvers.identify.model import DSNM_SIM
    from solvers.kinematics import read_recording, read_rig

    blind = Path(__file__).resolve().parent / "blind" / "data"
    rec = read_recording(blind / f"{case_name}.c3d")
    rig = read_rig(blind / f"{case_name}.rig.json")
    prob = problem_for(rec, rig)
    s = prob.samples
    print(f"{case_name}: {s.n_cycles} cycles, {len(s.labels)} markers, {s.y_m.shape[0]} samples; 3R baseline "
          f"({len(prob.nominal_specs)} nominal + {len(prob.driver_specs)} driver parameters, "
          f"{len(prob.effects)} candidates); load average {os.getloadavg()[0]:.2f}", flush=True)
    per_run = {}
    for method, atol in (("auto", DSNM_SIM["atol"]), ("LSODA", 1e-8)):
        p = problem_for(rec, rig, sim_kw={"method": method, "atol": atol})
        p.predict(dict(p.nominal))                       # the cold run (and the JIT) once
        c0 = time.process_time()
        for i in range(4):
            p.predict({**p.nominal, "spar_es_rel": 1.0 + 0.01 * (i + 1)})
        per_run[method] = (time.process_time() - c0) / 4
        print(f"  one warm DSNM run, {method:5s}: {per_run[method]:.3f} s CPU", flush=True)
    print(f"  ratio LSODA / compiled BDF per run: {per_run['LSODA'] / per_run['auto']:.2f}")
    out = {}
    for method in (("auto", "LSODA") if lsoda else ("auto",)):
        kw = {} if method == "auto" else {"method": "LSODA", "atol": 1e-8}
        p = problem_for(rec, rig, sim_kw=kw)
        pr = cProfile.Profile() if profile else None
        c0 = time.process_time()
        if pr:
            pr.enable()
        from solvers.identify.select import search
        res = search(p, cpu_budget_s=budget_s)
        if pr:
            pr.disable()
        cpu = time.process_time() - c0
        out[method] = cpu
        print(f"  diagnosis on {method:5s}: {cpu:.0f} s CPU, {p.n_evaluations} DSNM runs "
              f"({p.sim_cpu_s:.0f} s of it integrating), accepted {list(res.accepted) or 'nothing'}"
              f"{'; stopped: ' + res.stopped if res.stopped else ''}; target 120 s", flush=True)
        if pr:
            pstats.Stats(pr).sort_stats("cumulative").print_stats(25)
    if lsoda:
        print(f"  ratio LSODA / compiled BDF per diagnosis: {out['LSODA'] / out['auto']:.2f}")
    return 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speed", action="store_true", help="the cost of one blind-suite diagnosis (docstring)")
    ap.add_argument("--case", default="drag-ccm", help="--speed: the blind-suite recording")
    ap.add_argument("--budget", type=float, default=900.0, help="--speed: CPU budget of the diagnosis (s)")
    ap.add_argument("--lsoda", action="store_true", help="--speed: also the whole diagnosis on LSODA")
    ap.add_argument("--profile", action="store_true", help="--speed: cProfile the diagnosis")
    ap.add_argument("--cycles", type=int, default=10)
    ap.add_argument("--quick", action="store_true", help="only a few cases")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--only", default=None, help="comma-separated case names")
    ap.add_argument("--contact", action="store_true", help="also the contact cases")
    a = ap.parse_args()
    if a.speed:
        return speed(a.case, a.budget, a.lsoda, a.profile)
    cases = [c for c in SUITE + (CONTACT if a.contact else []) if (not a.quick or c[0] in QUICK) and (a.only is None or c[0] in a.only.split(","))]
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
        case = make_case(name, conc, mis, n_cycles=a.cycles, seed=a.seed + 17 * i, dropout=0.05, jitter=0.0,
                         nominal=CONTACT_NOMINAL if name in CONTACT_NAMES else None)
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
