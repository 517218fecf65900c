"""Archive: corrupt/partial lines detected with a clear message, intact records kept;
GAIT features: initial population, duplicates reused, failures and infeasible designs
recorded and not fatal."""
import json

import numpy as np
import pytest

from solvers.optimize import Study, initial_population, parse_study, read_archive
from tests._study_util import strip_times, zdt1_doc


def _run(tmp_path, doc, name="z.archive.jsonl", resume=False):
    return Study(parse_study(doc), tmp_path / name, workers=1).run(resume=resume)


def test_corrupt_and_partial_lines_detected_and_intact_kept(tmp_path):
    _run(tmp_path, zdt1_doc(gens=2))
    path = tmp_path / "z.archive.jsonl"
    good = read_archive(path)
    assert not good.problems and len(good.records) == 36
    lines = path.read_bytes().split(b"\n")
    lines[5] = lines[5][:20]                                   # torn line in the middle
    lines[9] = b'{"type": "eval", "id": "x"}'                  # valid JSON, bad record
    lines[12] = b"\xff\xfe garbage"
    data = b"\n".join(lines[:-1]) + b"\n" + lines[-2][:15]     # and a partial last line
    path.write_bytes(data)
    c = read_archive(path)
    msg = c.message()
    assert [p.line for p in c.problems] == [6, 10, 13, len(lines)]
    assert "partial last line" in msg and "line 6" in msg and "intact record(s) kept" in msg
    ids = {r["id"] for r in c.records}
    assert len(ids) == 36 - 3 and {4, 8, 11}.isdisjoint(ids)
    assert c.problems[1].reason.startswith("field 'id'")


def test_resume_over_damaged_archive_reevaluates_only_lost(tmp_path):
    _run(tmp_path, zdt1_doc(gens=2))
    path = tmp_path / "z.archive.jsonl"
    ref = read_archive(path).records
    # drop the checkpoint and tear the last record: resume must rebuild everything
    (tmp_path / "z.archive.jsonl.checkpoint.json").unlink()
    raw = path.read_bytes()
    path.write_bytes(raw[: len(raw) - 30])
    before = read_archive(path)
    assert [p.line for p in before.problems] == [37] and "partial" in before.problems[0].reason
    res = _run(tmp_path, zdt1_doc(gens=2), resume=True)
    c = read_archive(path)
    # the torn line stays where it was (append-only), closed off, and is skipped
    assert [p.line for p in c.problems] == [37] and "not valid JSON" in c.problems[0].reason
    assert strip_times(c.records) == strip_times(ref)
    assert res.corrupt_lines == 1 and "unusable" in res.messages[0]


def test_initial_population_evenly_spaced_and_permuted():
    rng = np.random.default_rng(0)
    X = initial_population(np.array([0.0, 10.0]), np.array([1.0, 20.0]), 11, rng)
    for j, (lo, hi) in enumerate([(0, 1), (10, 20)]):
        assert np.allclose(np.sort(X[:, j]), np.linspace(lo, hi, 11))
    assert not np.allclose(X[:, 0], np.linspace(0, 1, 11))          # permuted
    assert not np.allclose(np.argsort(X[:, 0]), np.argsort(X[:, 1]))  # independently


def test_duplicates_within_tolerance_reuse_results(tmp_path):
    # a coarse tolerance makes near-repeats duplicates: they are recorded, never evaluated
    doc = zdt1_doc(gens=6, duplicate_tolerance=0.05)
    res = _run(tmp_path, doc)
    recs = read_archive(tmp_path / "z.archive.jsonl").records
    dups = [r for r in recs if r["status"] == "duplicate"]
    assert dups, "expected some repeats at 5 % tolerance"
    by_id = {r["id"]: r for r in recs}
    for d in dups:
        src = by_id[d["source"]]
        assert src["status"] in ("ok", "failed") and src["id"] < d["id"]
        xd, xs = np.array(list(d["inputs"].values())), np.array(list(src["inputs"].values()))
        assert np.all(np.abs(xd - xs) <= 0.05 + 1e-12)
        assert d["outputs"] == src["outputs"] and d["F"] == src["F"] and d["time_s"] == 0.0
    assert res.evaluations == len(recs) - len(dups)
    # evaluated designs are pairwise further apart than the tolerance
    X = np.array([list(r["inputs"].values()) for r in recs if r["status"] == "ok"])
    d = np.max(np.abs(X[:, None, :] - X[None, :, :]), axis=2) + np.eye(len(X))
    assert d.min() > 0.05


def test_failures_and_infeasible_recorded_not_fatal(tmp_path):
    doc = zdt1_doc(gens=4, family_params={"fail_x1_between": [0.3, 0.45]},
                   constraints={"linear": [{"coefficients": {"x1": 1, "x2": 1}, "upper": 1.5}]})
    res = _run(tmp_path, doc)
    recs = read_archive(tmp_path / "z.archive.jsonl").records
    failed = [r for r in recs if r["status"] == "failed"]
    infeas = [r for r in recs if r["status"] == "infeasible"]
    assert failed and infeas
    assert all(0.3 <= r["inputs"]["x1"] <= 0.45 and "injected failure" in r["error"] and r["outputs"] is None
               for r in failed)
    assert all(r["inputs"]["x1"] + r["inputs"]["x2"] > 1.5 and r["cv"] > 0 and r["outputs"] is None
               for r in infeas)
    ok = [r for r in recs if r["status"] == "ok"]
    assert all(r["inputs"]["x1"] + r["inputs"]["x2"] <= 1.5 for r in ok)
    assert res.generations == 4 and res.evaluations == len(ok) + len(failed)
    # the APOF holds only ok designs
    from solvers.insight import apof
    assert all(r["status"] == "ok" for r in apof(recs))


def test_existing_archive_needs_resume_and_matching_study(tmp_path):
    _run(tmp_path, zdt1_doc(gens=1))
    with pytest.raises(ValueError, match="already exists"):
        _run(tmp_path, zdt1_doc(gens=1))
    with pytest.raises(ValueError, match="belongs to another study"):
        _run(tmp_path, zdt1_doc(gens=1, seed=99), resume=True)
    # resuming a finished study with a larger budget continues it
    res = _run(tmp_path, zdt1_doc(gens=3), resume=True)
    assert res.generations == 3 and res.designs == 12 * 4
