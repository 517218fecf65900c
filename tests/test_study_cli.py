"""`workbench study` per SPEC §9: one JSON object on stdout, exit 0/2."""
import json
import os
import subprocess
import sys
from pathlib import Path

from tests._study_util import write_study, zdt1_doc

ROOT = Path(__file__).resolve().parents[1]


def _cli(*args):
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", PYTHONPATH=str(ROOT))
    p = subprocess.run([sys.executable, "-m", "workbench", "study", *args, "--json"], cwd=ROOT, env=env,
                       capture_output=True, text=True)
    return p.returncode, json.loads(p.stdout), p.stderr


def test_cli_runs_resumes_and_refuses_bad_input(tmp_path):
    study = write_study(tmp_path, zdt1_doc(gens=2))
    rc, out, _ = _cli(str(study), "--workers", "1")
    assert rc == 0
    assert {"evaluations", "unique", "apof_size", "archive", "seconds"} <= set(out)
    assert out["evaluations"] == 36 and out["unique"] == 36 and Path(out["archive"]).exists()
    rc, out2, err = _cli(str(study), "--workers", "1")
    assert rc == 2 and "already exists" in out2["error"]
    rc, out3, _ = _cli(str(study), "--resume", "--workers", "1")
    assert rc == 0 and out3["evaluations"] == 36            # nothing re-evaluated
    bad = write_study(tmp_path, {**zdt1_doc(), "budget": {"population": 12}}, "bad.json")
    rc, out4, _ = _cli(str(bad))
    assert rc == 2 and "generations" in out4["error"]
    rc, out5, _ = _cli(str(study), "--workers", "0")
    assert rc == 2 and "--workers" in out5["error"]
