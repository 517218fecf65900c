"""Evaluation cache (issue 17): shared across studies and reruns, keyed by family, model
version, family parameters and design; a killed study loses no finished evaluation."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from solvers.optimize import Study, parse_study, read_archive
from solvers.optimize.cache import EvalCache, cache_key
from tests._study_util import strip_times, write_study, zdt1_doc

ROOT = Path(__file__).resolve().parents[1]


def _cache_keys(path: Path) -> list[str]:
    out = []
    for line in path.read_bytes().split(b"\n"):
        try:
            rec = json.loads(line)
        except ValueError:
            continue
        if rec.get("type") == "result":
            out.append(rec["key"])
    return out


def _evaluated(records):
    return [r for r in records if r["status"] in ("ok", "failed")]


def test_a_second_overlapping_study_reuses_the_first_ones_evaluations(tmp_path):
    a = zdt1_doc(archive="a.archive.jsonl", pop=8, gens=2, seed=3, cache="shared.cache.jsonl")
    b = dict(a, name="b", archive="b.archive.jsonl", budget={"population": 8, "generations": 4})
    ra = Study(parse_study(a), tmp_path / "a.archive.jsonl").run()
    rb = Study(parse_study(b), tmp_path / "b.archive.jsonl", workers=1).run()
    recs_a = _evaluated(read_archive(tmp_path / "a.archive.jsonl").records)
    recs_b = _evaluated(read_archive(tmp_path / "b.archive.jsonl").records)
    # b repeats a's three generations exactly (same seed): every one of them comes from the cache
    early = [r for r in recs_b if r["gen"] <= 2]
    assert len(early) == len(recs_a) == ra.evaluations > 0
    assert all(r.get("cached") for r in early)
    assert [r["outputs"] for r in early] == [r["outputs"] for r in recs_a]
    assert not any(r.get("cached") for r in recs_b if r["gen"] > 2)
    # the model ran once per distinct design over both studies
    keys = _cache_keys(tmp_path / "shared.cache.jsonl")
    assert len(keys) == len(set(keys)) == ra.evaluations + (rb.evaluations - len(early))


def test_the_key_covers_family_parameters_and_model_version(tmp_path):
    x = {"x1": 0.25, "x2": 0.5}
    k = cache_key("zdt1", "1", {"size_mm": 2.4}, x)
    assert k == cache_key("zdt1", "1", {"size_mm": 2.4}, dict(reversed(list(x.items()))))
    assert k != cache_key("zdt1", "1", {"size_mm": 4.0}, x)           # another mesh level
    assert k != cache_key("zdt1", "2", {"size_mm": 2.4}, x)           # another solver version
    assert k != cache_key("zdt1", "1", {"size_mm": 2.4}, {"x1": 0.25, "x2": 0.5 + 1e-15})
    with EvalCache(tmp_path / "c.jsonl") as c:
        assert c.put(k, "zdt1", "1", {}, x, {"status": "ok", "outputs": {"f1": 1.0}, "error": None, "time_s": 1})
        # a lost worker is not a property of the design: not cached, evaluated again next time
        assert not c.put("k2", "zdt1", "1", {}, x, {"status": "failed", "outputs": None,
                                                    "error": "KilledWorker: gone", "time_s": 1})
    with (tmp_path / "c.jsonl").open("ab") as fh:
        fh.write(b'{"type": "result", "key": "tor')                                  # torn last line
    c = EvalCache(tmp_path / "c.jsonl")
    assert len(c) == 1 and c.problems == 1 and c.get(k)["outputs"] == {"f1": 1.0}
    c.close()


def test_sigkill_of_a_pooled_study_loses_no_finished_evaluation(tmp_path):
    """Two pool workers finish out of order; results still unconsumed when SIGKILL arrives
    are in the cache, so the resumed study evaluates every design exactly once."""
    doc = zdt1_doc(pop=10, gens=3, seed=7, family_params={"delay_s": 0.05}, cache="z.cache.jsonl")
    killed, ref = tmp_path / "killed", tmp_path / "ref"
    killed.mkdir(), ref.mkdir()
    study = write_study(killed, doc)
    cache = killed / "z.cache.jsonl"
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-m", "workbench", "study", str(study), "--workers", "2", "--json"],
                            cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    try:
        while (not cache.exists() or len(_cache_keys(cache)) < 15) and proc.poll() is None:
            time.sleep(0.005)
        os.killpg(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
    assert proc.returncode == -signal.SIGKILL, "the study must have been killed, not finished"
    n_cached = len(_cache_keys(cache))
    n_archived = len(_evaluated(read_archive(killed / "z.archive.jsonl").records))
    res = Study(parse_study(doc), killed / "z.archive.jsonl", workers=1).run(resume=True)
    keys = _cache_keys(cache)
    assert len(keys) == len(set(keys)) == res.evaluations        # nothing evaluated twice
    after = read_archive(killed / "z.archive.jsonl").records
    # every evaluation finished before the kill but not yet archived came from the cache
    assert sum(1 for r in after if r.get("cached")) == n_cached - n_archived
    uninterrupted = Study(parse_study(dict(doc, cache=None)), ref / "z.archive.jsonl", workers=1).run()
    strip = lambda recs: [{k: v for k, v in r.items() if k != "cached"} for r in strip_times(recs)]  # noqa: E731
    assert strip(after) == strip(read_archive(ref / "z.archive.jsonl").records)
    assert res.apof_size == uninterrupted.apof_size


def test_multi_fidelity_study_reports_only_confirmed_designs(tmp_path):
    """Screening on a biased cheap model; every APOF point is a confirmation run whose
    outputs are the exact model's, and no screened design is ever on the reported APOF."""
    import math
    from solvers.insight import apof
    doc = zdt1_doc(pop=10, gens=3, seed=2, family_params={"f2_bias": 0.4},
                   confirm={"family_params": {"f2_bias": 0.0}}, cache="z.cache.jsonl")
    res = Study(parse_study(doc), tmp_path / "z.archive.jsonl", workers=1).run()
    recs = read_archive(tmp_path / "z.archive.jsonl").records
    screened = [r for r in recs if r["status"] == "screened"]
    confirmed = [r for r in recs if r.get("fidelity") == "confirm"]
    assert len(screened) == res.evaluations - len(confirmed) > len(confirmed) > 0
    assert all(r["status"] == "ok" for r in confirmed)
    by_id = {r["id"]: r for r in recs}
    for r in confirmed:
        x = [r["inputs"][f"x{i + 1}"] for i in range(3)]
        g = 1 + 9 * (x[1] + x[2]) / 2
        assert r["outputs"]["f2"] == g * (1 - math.sqrt(x[0] / g))           # the exact model
        src = by_id[r["screened_id"]]
        assert src["status"] == "screened" and src["inputs"] == r["inputs"]
        assert src["outputs"]["f2"] > r["outputs"]["f2"]                      # the biased screen
    front = apof(recs)
    assert len(front) == res.apof_size > 0
    assert all(r.get("fidelity") == "confirm" for r in front)
    # a resumed, finished study confirms nothing again (archive and cache reuse)
    n = len(recs)
    Study(parse_study(doc), tmp_path / "z.archive.jsonl", workers=1).run(resume=True)
    assert len(read_archive(tmp_path / "z.archive.jsonl").records) == n
