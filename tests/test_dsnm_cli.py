"""`workbench dsnm` per SPEC §9."""
import json

import numpy as np

from geometry.wing import layout_preset
from solvers.dsnm import Trajectory
from solvers.io import atomic_write_json
from workbench.cli import main


def _run(capsys, argv):
    code = main(argv)
    out = capsys.readouterr().out.strip().splitlines()
    return code, json.loads(out[-1])


def test_cli_preset_json_and_npz(tmp_path, capsys):
    out = tmp_path / "t.npz"
    code, js = _run(capsys, ["dsnm", "--preset", "csa-40", "--cycles", "2", "--rigid-spar", "--out", str(out), "--json"])
    assert code == 0
    assert set(js["objectives"]) == {"phi_tip_deg", "theta_tip_deg", "x_tip_us_pct", "x_tip_ds_pct"}
    for k in ("links", "dof", "cycles_run", "steady", "max_constraint_error", "seconds"):
        assert k in js
    assert js["links"] == 3 and js["dof"] == 3 and js["cycles_run"] == 2
    tr = Trajectory.load_npz(out)
    assert tr.objectives() == js["objectives"]


def test_cli_session_file(tmp_path, capsys):
    s = tmp_path / "s.json"
    atomic_write_json(s, {"schema": "session/1", "wing": layout_preset("csb-40").to_dict()})
    code, js = _run(capsys, ["dsnm", str(s), "--cycles", "1", "--rigid-spar", "--json"])
    assert code == 0 and js["links"] == 3 and js["objectives"]["phi_tip_deg"] > 0


def test_cli_bad_input_exit_2(tmp_path, capsys):
    code, js = _run(capsys, ["dsnm", "--preset", "nope", "--json"])
    assert code == 2 and "nope" in js["error"]
    code, js = _run(capsys, ["dsnm", "--preset", "csa-40", "--cycles", "0", "--json"])
    assert code == 2 and "cycles" in js["error"]
    bad = tmp_path / "bad.json"
    bad.write_text('{"wing": {"kind": "full", "les": {"length_m": -1, "diameter_m": 0.004}}}')
    code, js = _run(capsys, ["dsnm", str(bad), "--json"])
    assert code == 2 and "length_m" in js["error"]
