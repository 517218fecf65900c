"""Score `workbench diagnose` on the blind Exudyn suite (issue 16 acceptance).

Runs ``python -m workbench.cli diagnose REC --rig RIG --json`` on every recording
of ``manifest.json`` (each in its own process, with a per-recording CPU budget: a
run past it is killed and recorded as "hung"), compares the JSON with the truth
of the manifest (which only this script reads) and prints:

* the confusion table (rows: concealed effect, the first of a pair; columns: the
  top finding, or "none", "hung", "error");
* per case: top finding right (it names the concealed effect, or for an effect
  outside the library points at the right place and axis), every concealed
  effect found, effects reported that are not there, held-out RMSE after the fix
  over the noise floor, named parameters within 25 %, seconds (wall and CPU);
* the acceptance figures of issue 16 (≥ 85 % top right, no finding on any
  control, ≥ 90 % of cases without a spurious effect, RMSE ≤ 1.1× noise floor,
  parameters within 25 %).

It accepts both JSON shapes of SPEC §9 (findings [{effect, where, params, ...}]
with params as {name: number} or {name: {si|value, ...}} or [{name, value}]).
Results go to a JSON file (``--out``).

    python benchmarks/blind/score.py [--only a,b] [--timeout 600] [--wall-cap 3600] [--jobs 2] [--repo DIR]
                                     [--cpu-budget S] [--out FILE] [--rescore FILE]

The timeout counts CPU seconds of the diagnosis process (read from /proc), so a
loaded shared machine does not turn a slow run into a "hung" one; the wall cap
is the backstop.
"""
from __future__ import annotations

import argparse
import json
import re
import math
import os
import signal
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent.parent

#: words a finding may use for a place / an axis (the manifest says "mount", "ccm", "outboard spar", …)
PLACE_WORDS = {
    "mount": ["mount", "clamp", "root", "hub", "pivot", "driver", "bearing"],
    "ccm": ["ccm", "cj", "compliant joint", "hinge", "contact"],
    "outboard": ["outboard", "tip", "outer"],
    "tip": ["tip", "outboard", "outer"],
    "spar": ["spar", "3r", "link", "segment"],
    "camera": ["camera", "frame", "measurement"],
}
AXIS_WORDS = {
    "x": ["about x", "axis x", "x axis", "x-axis", "bending", "flap", "'x'", '"x"', "along x", "in x", "(x)",
          "φ", "phi", "forward"],
    "z": ["about z", "axis z", "z axis", "z-axis", "sweep", "'z'", '"z"', "along z", "in z", "(z)", "ψ", "psi",
          "vertical", "normal"],
    "y": ["about y", "axis y", "y axis", "twist", "'y'", '"y"', "θ", "theta", "spanwise"],
}


# ------------------------------------------------------------------------------------------------ running
def _cpu_of(pid: int) -> float:
    """CPU seconds (user + system, with waited-for children) of a running process, from /proc."""
    try:
        f = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        return sum(int(x) for x in f[11:15]) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return 0.0


def run_one(rec: Path, rig: Path, timeout: float, repo: Path, python: str, wall_cap: float,
            cpu_budget: float | None = None) -> dict:
    """One diagnosis in its own process group; returns status, stdout JSON, wall and CPU seconds.
    ``timeout``: CPU seconds before the run counts as hung; ``wall_cap``: wall seconds, likewise;
    ``cpu_budget``: the diagnosis' own cost bound (``--cpu-budget``: it stops itself and says so)."""
    env = dict(os.environ)
    for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "NUMBA_NUM_THREADS", "MKL_NUM_THREADS"):
        env.setdefault(k, "1")
    # a launcher that runs the CLI as `python -m workbench.cli` would and reports its own CPU (plus that of
    # any worker processes it waited for) on stderr at exit
    launcher = ("import atexit, resource, runpy, sys, time\n"
                "def _cpu():\n"
                "    c = resource.getrusage(resource.RUSAGE_CHILDREN)\n"
                "    sys.stderr.write(f'\\nBLIND_CPU_S={time.process_time() + c.ru_utime + c.ru_stime:.3f}\\n')\n"
                "atexit.register(_cpu)\n"
                "sys.argv = ['workbench'] + sys.argv[1:]\n"
                "runpy.run_module('workbench.cli', run_name='__main__')\n")
    cmd = [python, "-c", launcher, "diagnose", str(rec), "--rig", str(rig), "--json"]
    if cpu_budget is not None:
        cmd += ["--cpu-budget", f"{cpu_budget:g}"]
    t0 = time.perf_counter()
    p = subprocess.Popen(cmd, cwd=str(repo), stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env,
                         start_new_session=True, text=True)
    status = "ok"
    box: dict = {}

    def reader():
        box["out"], box["err"] = p.communicate()

    th = threading.Thread(target=reader, daemon=True)
    th.start()
    # the budget is CPU seconds of the diagnosis process (a shared, loaded machine stretches wall time),
    # with a wall-clock cap as a backstop
    cpu_seen = 0.0
    while th.is_alive():
        th.join(1.0)
        if not th.is_alive():
            break
        cpu_seen = max(cpu_seen, _cpu_of(p.pid))
        if cpu_seen > timeout or time.perf_counter() - t0 > wall_cap:
            status = "hung"
            try:
                os.killpg(p.pid, signal.SIGKILL)    # the group this script started for this run only
            except ProcessLookupError:
                pass
            th.join(30)
            break
    wall = time.perf_counter() - t0
    out, err = box.get("out", "") or "", box.get("err", "") or ""
    cpu = cpu_seen if status == "hung" else None
    for line in err.splitlines()[::-1]:
        if line.startswith("BLIND_CPU_S="):
            cpu = float(line.split("=", 1)[1])
            break
    data = None
    if status == "ok":
        try:
            data = json.loads(out)
        except json.JSONDecodeError:
            try:
                data = json.loads(out[out.index("{"):])
            except (ValueError, json.JSONDecodeError):
                data = None
        if p.returncode != 0:
            status = "error"
        elif not isinstance(data, dict):
            status = "bad-json"
    return {"status": status, "returncode": p.returncode, "wall_s": wall, "cpu_s": cpu, "json": data,
            "stderr_tail": err[-1500:]}


# ------------------------------------------------------------------------------------------------ reading
def _num(v):
    if isinstance(v, bool):
        return None
    if isinstance(v, (int, float)):
        return float(v) if math.isfinite(float(v)) else None
    if isinstance(v, dict):
        for k in ("si", "value", "val", "estimate"):
            if k in v:
                return _num(v[k])
    return None


def param_items(obj) -> list[tuple[str, float]]:
    """(name, value) pairs from a params object of any of the accepted shapes."""
    out = []
    if isinstance(obj, dict):
        for k, v in obj.items():
            x = _num(v)
            if x is not None:
                out.append((str(k), x))
    elif isinstance(obj, list):
        for it in obj:
            if isinstance(it, dict) and "name" in it:
                x = _num(it)
                if x is not None:
                    out.append((str(it["name"]), x))
    return out


def findings_of(d: dict) -> list[dict]:
    f = d.get("findings") or []
    return [x for x in f if isinstance(x, dict)]


def finding_name(f: dict) -> str:
    return str(f.get("effect") or f.get("name") or f.get("candidate") or "?")


def finding_text(f: dict) -> str:
    keep = {k: v for k, v in f.items() if k in ("effect", "name", "title", "where", "place", "axis", "candidate",
                                                 "kind", "term", "location", "note", "text")}
    txt = json.dumps(keep, ensure_ascii=False).lower()
    # "… mm from the root" is a station, not a place: every structural title has it, and "root" is a
    # mount word (session 11: CCM findings scored as the mount through it); the station number stays
    return re.sub(r"from the (wing )?root", "along the span", txt)


def _names_match(name: str, lib: list[str]) -> bool:
    n = name.lower()
    return any(k.lower() in n for k in lib)


def place_axis_match(f: dict, eff: dict) -> bool:
    """Does finding ``f`` point at the place and (one of) the axes of a manifest effect?"""
    txt = finding_text(f)
    place = eff["place"].lower()
    keys = [w for k, words in PLACE_WORDS.items() if k in place for w in words] or [place]
    if not any(k in txt for k in keys):
        return False
    if "spar at" in place:                         # a located defect: the finding's station within 6 cm
        try:
            at = float(place.split("spar at")[1].split("m")[0])
        except ValueError:
            at = None
        if at is not None:
            import re
            nums = [float(x) for x in re.findall(r"(\d+(?:\.\d+)?)\s*(?:mm|m\b)", txt)]
            vals = [x / 1000 if x > 2 else x for x in nums]
            if vals and not any(abs(v - at) < 0.06 for v in vals):
                return False
    axes = eff["axis"] if isinstance(eff["axis"], list) else [eff["axis"]]
    ax = [a for s in axes for a in s]
    return any(w in txt for a in ax for w in AXIS_WORDS.get(a, []))


def explains(f: dict, eff: dict) -> bool:
    """A finding explains a concealed effect: it names it (library effect) or points at its place and axis
    (outside the library: a structural candidate or the nonparametric term)."""
    if eff["in_library"] and _names_match(finding_name(f), eff["library_names"]):
        return True
    if not eff["in_library"]:
        return place_axis_match(f, eff)
    return False


def all_params(d: dict) -> list[tuple[str, float]]:
    """Every reported parameter, the final model's first (then the re-tuned baseline's, then findings')."""
    out = []
    for k in ("final_params", "retuned_params", "params", "nominal_params", "nominal"):
        out += param_items(d.get(k))
    for f in findings_of(d):
        out += param_items(f.get("params"))
    return out


#: the nominal parameters (manifest truth keys) and the name fragments a diagnosis may report them under
NOMINAL_KEYS = {
    "es_rel": (["spar_es", "es_rel", "modulus", "spar_flex"], "spar modulus Es (relative to the rig's)"),
    "beta_s": (["beta_s", "βs"], "spar damping βs (s)"),
    "ks": (["ks_nm", "ks_", "kphiphi", "k_phiphi"], "CJ bending stiffness ks (N·m/rad)"),
    "ka": (["ka_rel", "ka"], "CJ contact stiffness ka (relative)"),
    "phisc_deg": (["phi_sc", "phisc"], "CJ contact angle φsc"),
    "beta_c": (["beta_c", "βc"], "CJ damping βc (s)"),
}


def nominal_items(case: dict) -> list[dict]:
    """Es always, ks on a CCM rig, and every mis-set nominal parameter (truth from the manifest)."""
    keys = ["es_rel"] + (["ks"] if case["kind"] == "ccm" else [])
    keys += [k for k in case.get("mis_set", {}) if k not in keys and k in NOMINAL_KEYS]
    out = []
    for k in keys:
        frag, what = NOMINAL_KEYS[k]
        t = case["truth"][k]
        it = {"keys": frag, "what": what, "truth": t}
        if k == "es_rel":
            it = {"keys": frag, "what": what, "truth": t * 134e9, "rel_truth": t / case["rig_nominal"]["es_rel"]}
        elif k == "phisc_deg":
            it["truth"] = math.radians(t)
            it["deg_truth"] = t
        out.append(it)
    return out


def param_checks(d: dict, case: dict) -> list[dict]:
    """Each manifest comparison: the first matching parameter the diagnosis reports, and whether it is within 25 %."""
    ps = all_params(d)
    found_names = [finding_name(f) for f in findings_of(d)]
    checks = []
    items = nominal_items(case)
    for e in case.get("effects", []):
        if any(_names_match(n, e["library_names"]) for n in found_names) if e["in_library"] else False:
            items += e.get("compare", [])
    for it in items:
        keys = [k.lower() for k in it["keys"]]
        hit = next(((n, v) for n, v in ps if any(k in n.lower() for k in keys)), None)
        if hit is None:
            checks.append({"what": it.get("what", keys[0]), "found": None, "ok": None})
            continue
        n, v = hit
        truth = it["truth"]
        if "rel_truth" in it and ("rel" in n.lower() or abs(v) < 50):   # Es reported relative to the rig's
            truth = it["rel_truth"]
        if "flex" in n.lower() and "rel_truth" in it:                   # Enominal/Es
            truth = 1.0 / it["rel_truth"]
        if "deg_truth" in it and abs(v) > 0.5:                          # φsc reported in degrees
            truth = it["deg_truth"]
        ok = truth != 0 and abs(v / truth - 1) <= 0.25
        checks.append({"what": it.get("what", keys[0]), "param": n, "value": v, "truth": truth,
                       "rel_err": (v / truth - 1) if truth else None, "ok": bool(ok)})
    return checks


def rmse_ratio(d: dict):
    nf = _num(d.get("noise_floor_pct"))
    after = _num(d.get("rmse_pct_final"))
    if after is None:
        fs = findings_of(d)
        after = _num(fs[-1].get("rmse_pct_after")) if fs else _num(d.get("rmse_pct_retuned"))
    if after is None:
        after = _num(d.get("rmse_pct_after"))
    return (after / nf) if (after is not None and nf) else None


def score_case(case: dict, run: dict) -> dict:
    effs = case.get("effects", [])
    row = {"name": case["name"], "category": case["category"], "contact": case.get("contact", False),
           "concealed": [e["effect"] for e in effs], "status": run["status"], "wall_s": round(run["wall_s"], 1),
           "cpu_s": run.get("cpu_s")}
    d = run.get("json") if run["status"] == "ok" else None
    if d is None:
        row.update({"top": run["status"], "found": [], "top_ok": False, "all_found": False, "spurious": None,
                    "rmse_over_noise": None, "params": [], "stderr_tail": run.get("stderr_tail", "")[-400:]})
        return row
    fs = findings_of(d)
    names = [finding_name(f) for f in fs]
    row["found"] = names
    row["top"] = names[0] if names else "none"
    if not effs:
        row["top_ok"] = not fs
        row["all_found"] = not fs
        row["spurious"] = names
    else:
        row["top_ok"] = bool(fs) and any(explains(fs[0], e) for e in effs)
        row["all_found"] = all(any(explains(f, e) for f in fs) for e in effs)
        row["spurious"] = [finding_name(f) for f in fs if not any(explains(f, e) for e in effs)]
    row["unexplained"] = d.get("unexplained")
    row["rmse_over_noise"] = rmse_ratio(d)
    row["params"] = param_checks(d, case)
    for k in ("seconds", "cpu_s", "evaluations"):
        if k in d:
            row[f"diag_{k}"] = d[k]
    return row


# ------------------------------------------------------------------------------------------------ report
def confusion(rows: list[dict]) -> str:
    truth = [r["concealed"][0] if r["concealed"] else "none" for r in rows]
    top = [r["top"] for r in rows]
    cols = sorted(set(top) | {"none"})
    rws = sorted(set(truth))
    head = "concealed \\ top"
    w = max(len(s) for s in rws + [head]) + 1
    cw = max(8, max(len(c) for c in cols) + 1)
    lines = [f"{head:{w}s}" + "".join(f"{c:>{cw}s}" for c in cols)]
    for t in rws:
        lines.append(f"{t:{w}s}" + "".join(
            f"{sum(1 for a, b in zip(truth, top) if a == t and b == c) or '.':>{cw}}" for c in cols))
    return "\n".join(lines)


def summary(rows: list[dict]) -> dict:
    n = len(rows)
    eff = [r for r in rows if r["concealed"]]
    ctrl = [r for r in rows if not r["concealed"]]
    done = [r for r in rows if r["status"] == "ok"]
    ratios = [r["rmse_over_noise"] for r in done if r["rmse_over_noise"] is not None]
    pc = [c for r in done for c in r["params"] if c["ok"] is not None]
    s = {
        "cases": n, "finished": len(done), "hung": sum(r["status"] == "hung" for r in rows),
        "errors": sum(r["status"] in ("error", "bad-json") for r in rows),
        "stopped_at_budget": sum(bool(((r.get("run") or {}).get("json") or {}).get("stopped")) for r in rows),
        "top_right_pct": 100 * sum(r["top_ok"] for r in rows) / n if n else None,
        "top_right_effect_cases_pct": 100 * sum(r["top_ok"] for r in eff) / len(eff) if eff else None,
        "controls_clean": f"{sum(r['top_ok'] for r in ctrl)}/{len(ctrl)}",
        "no_spurious_pct": 100 * sum(r["status"] == "ok" and not r["spurious"] for r in rows) / n if n else None,
        "rmse_within_1p1_noise": f"{sum(x <= 1.1 for x in ratios)}/{len(ratios)}",
        "rmse_over_noise_median": sorted(ratios)[len(ratios) // 2] if ratios else None,
        "params_within_25pct": f"{sum(c['ok'] for c in pc)}/{len(pc)}",
        "mean_wall_s_finished": sum(r["wall_s"] for r in done) / len(done) if done else None,
        "mean_cpu_s_finished": (sum(r["cpu_s"] for r in done if r.get("cpu_s") is not None)
                                / max(1, sum(r.get("cpu_s") is not None for r in done))) if done else None,
    }
    s["acceptance"] = {
        "top right >= 85 % of effect cases": (s["top_right_effect_cases_pct"] is not None
                                              and s["top_right_effect_cases_pct"] >= 85),
        "no finding on any control": bool(ctrl) and all(r["top_ok"] for r in ctrl),
        "no spurious >= 90 %": s["no_spurious_pct"] is not None and s["no_spurious_pct"] >= 90,
        "rmse <= 1.1 noise (all finished)": bool(ratios) and all(x <= 1.1 for x in ratios) and len(done) == n,
        "params within 25 % (all)": bool(pc) and all(c["ok"] for c in pc),
        "no run hangs": s["hung"] == 0,
    }
    return s


def print_report(rows: list[dict], s: dict) -> None:
    print("\ncase                       status  top finding                 top  all  spurious"
          "                    rmse/nf  params<25%  wall s  cpu s")
    for r in rows:
        pc = [c for c in r["params"] if c["ok"] is not None]
        rr = "-" if r["rmse_over_noise"] is None else f"{r['rmse_over_noise']:.2f}"
        print(f"{r['name']:26s} {r['status']:7s} {r['top'][:27]:27s} {'Y' if r['top_ok'] else 'n':>3s}  "
              f"{'Y' if r['all_found'] else 'n':>3s}  {','.join(r['spurious'] or [])[:26]:26s} {rr:>8s}  "
              f"{sum(c['ok'] for c in pc)}/{len(pc):<9d} {r['wall_s']:6.0f} "
              f"{'-' if r.get('cpu_s') is None else format(r['cpu_s'], '6.0f'):>6s}")
    print("\nconfusion (rows: concealed effect, first of a pair; columns: top finding)")
    print(confusion(rows))
    print("\nsummary:", json.dumps({k: v for k, v in s.items() if k != "acceptance"}, indent=None))
    print("acceptance (issue 16):")
    for k, v in s["acceptance"].items():
        print(f"  {'PASS' if v else 'FAIL'}  {k}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default=None, help="comma-separated case names")
    ap.add_argument("--timeout", type=float, default=600.0,
                    help="CPU seconds per diagnosis before it counts as hung")
    ap.add_argument("--wall-cap", type=float, default=3600.0, help="wall seconds per diagnosis, likewise")
    ap.add_argument("--cpu-budget", type=float, default=None,
                    help="the diagnosis' own CPU budget (workbench diagnose --cpu-budget: it stops with what it "
                         "has and says so); the kill timeout then defaults to budget + 180 s")
    ap.add_argument("--jobs", type=int, default=2, help="diagnoses at a time")
    ap.add_argument("--repo", default=str(REPO), help="checkout whose workbench.cli is run (cwd of each run)")
    ap.add_argument("--python", default=sys.executable)
    ap.add_argument("--out", default=str(HERE / "results.json"))
    ap.add_argument("--rescore", default=None, help="score results JSON file(s) (comma-separated; a '.partial' file "
                                                    "of JSON lines too) again without running")
    a = ap.parse_args(argv)
    if a.cpu_budget is not None and "--timeout" not in (argv if argv is not None else sys.argv):
        a.timeout = a.cpu_budget + 180.0
    man = json.loads((HERE / "manifest.json").read_text())
    cases = man["cases"]
    if a.only:
        want = a.only.split(",")
        bad = set(want) - {c["name"] for c in cases}
        if bad:
            raise SystemExit(f"--only: unknown case(s) {sorted(bad)}")
        cases = [c for c in cases if c["name"] in want]
    if a.rescore:
        runs = {}
        for fn in a.rescore.split(","):
            text = Path(fn).read_text()
            if fn.endswith(".partial"):        # JSON lines written as the runs finished
                rows_in = [json.loads(x) for x in text.splitlines() if x.strip()]
            else:
                rows_in = json.loads(text)["rows"]
            runs.update({r["name"]: r["run"] for r in rows_in})
        cases = [c for c in cases if c["name"] in runs]
        results = [(c, runs[c["name"]]) for c in cases]
    else:
        partial = Path(str(a.out) + ".partial")
        partial.write_text("")
        lock = threading.Lock()

        def job(c):
            r = run_one(HERE / c["recording"], HERE / c["rig"], a.timeout, Path(a.repo), a.python, a.wall_cap,
                        a.cpu_budget)
            stopped = (r.get("json") or {}).get("stopped")
            print(f"{c['name']:26s} {r['status']:8s} {r['wall_s']:6.0f} s wall "
                  f"{r['cpu_s'] if r['cpu_s'] is not None else float('nan'):6.0f} s CPU"
                  f"{'  (stopped at its CPU budget)' if stopped else ''}", flush=True)
            with lock:      # each finished run at once (JSON lines: name, run), for --rescore of a partial run
                with partial.open("a") as fh:
                    fh.write(json.dumps({"name": c["name"], "run": r}, default=str) + "\n")
            return c, r
        with ThreadPoolExecutor(max_workers=max(1, a.jobs)) as ex:
            results = list(ex.map(job, cases))
    rows = []
    for c, r in results:
        row = score_case(c, r)
        row["run"] = r
        rows.append(row)
    s = summary(rows)
    print_report(rows, s)
    Path(a.out).write_text(json.dumps({"schema": "blind-results/1", "repo": a.repo, "timeout_cpu_s": a.timeout,
                                       "cpu_budget_s": a.cpu_budget,
                                       "summary": s, "rows": rows}, indent=1, default=str) + "\n")
    print(f"\nresults → {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
