"""Kill a study mid-generation with a real SIGKILL, resume it: the archive and APOF equal
an uninterrupted run with the same seed, and nothing evaluated is evaluated again."""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from solvers.insight import apof_indices
from solvers.optimize import Study, parse_study, read_archive
from tests._study_util import strip_times, write_study, zdt1_doc

ROOT = Path(__file__).resolve().parents[1]


def _lines(p: Path) -> int:
    return p.read_bytes().count(b"\n") if p.exists() else 0


def test_sigkill_mid_generation_then_resume_equals_uninterrupted(tmp_path):
    doc = zdt1_doc(pop=12, gens=5, seed=11, family_params={"delay_s": 0.03})
    killed_dir, ref_dir = tmp_path / "killed", tmp_path / "ref"
    killed_dir.mkdir(), ref_dir.mkdir()
    study = write_study(killed_dir, doc)
    archive = killed_dir / "z.archive.jsonl"
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", PYTHONPATH=str(ROOT))
    proc = subprocess.Popen([sys.executable, "-m", "workbench", "study", str(study), "--workers", "1", "--json"],
                            cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    target = 1 + 12 + 12 + 5          # header, generation 0, generation 1, five of generation 2
    try:
        while _lines(archive) < target and proc.poll() is None:
            time.sleep(0.005)
        os.killpg(proc.pid, signal.SIGKILL)
    finally:
        proc.wait()
    assert proc.returncode == -signal.SIGKILL, "the study must have been killed, not finished"
    before = read_archive(archive)
    n_before = len(before.records)
    assert 12 + 12 < n_before < 12 * 6, "killed inside generation 2"
    gens_before = {r["gen"] for r in before.records}
    assert max(gens_before) == 2

    res = Study(parse_study(doc), archive, workers=1).run(resume=True)
    after = read_archive(archive)
    ref = Study(parse_study(doc), ref_dir / "z.archive.jsonl", workers=1).run()
    ref_recs = read_archive(ref_dir / "z.archive.jsonl").records

    assert strip_times(after.records) == strip_times(ref_recs)
    assert res.apof_size == ref.apof_size and res.evaluations == ref.evaluations
    assert apof_indices(after.records) == apof_indices(ref_recs)
    # nothing evaluated twice: the records from before the kill are kept verbatim
    # (including their wall-clock times) and every (generation, slot) is recorded once
    assert after.records[:n_before] == before.records
    slots = [(r["gen"], r["slot"]) for r in after.records]
    assert len(slots) == len(set(slots)) == 12 * 6
    assert len(after.problems) <= 1          # at most the line being written when killed
