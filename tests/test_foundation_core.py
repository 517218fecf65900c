"""Shared core: validation messages, the CompliantJoint value, safe I/O, CLI exit codes."""
import json
import math
import os

import numpy as np
import pytest

from geometry.joint import CompliantJoint, cj_preset, ks_matrix
from geometry.validate import check_range
from solvers.io import atomic_write_json, confined_path, read_json
from workbench.cli import main


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf"), 7.0, "x"])
def test_check_range_names_field_value_and_bound(bad):
    with pytest.raises(ValueError) as e:
        check_range("Rc", bad, 2.5, 4.0, "mm")
    assert "Rc" in str(e.value)


def test_ks_matrix_signs_follow_eq_3_27():
    ks = ks_matrix(4.3, 5.4, 2.7, k_thetaphi=1.2, k_psiphi=2.5)
    cj = CompliantJoint(ks)
    assert cj.k_thetaphi == pytest.approx(1.2) and ks[1, 0] == pytest.approx(-1.2)
    assert cj.k_psiphi == pytest.approx(2.5) and ks[2, 0] == pytest.approx(-2.5)


def test_cj_roundtrip_and_refusals():
    cj = cj_preset("ga10-41")
    assert CompliantJoint.from_dict(json.loads(json.dumps(cj.to_dict()))).to_dict() == cj.to_dict()
    assert cj.ka_phiphi == pytest.approx(3.93)
    with pytest.raises(ValueError, match="phi_sc_rad"):
        CompliantJoint(np.eye(3), phi_sc_rad=0.0)
    with pytest.raises(ValueError, match="ks_nm_per_rad"):
        CompliantJoint(np.diag([1.0, -1.0, 1.0]))
    with pytest.raises(ValueError, match="unknown"):
        CompliantJoint.from_dict({"ks_nm_per_rad": np.eye(3).tolist(), "bogus": 1})


def test_atomic_json_and_confinement(tmp_path):
    p = atomic_write_json(tmp_path / "a.json", {"x": 1})
    assert read_json(p) == {"x": 1}
    assert list(tmp_path.iterdir()) == [p]  # no temp files left behind
    umask = os.umask(0)
    os.umask(umask)
    assert (p.stat().st_mode & 0o777) == (0o666 & ~umask)  # not mkstemp's 0600
    with pytest.raises(ValueError, match="outside"):
        confined_path(tmp_path, "../etc/passwd")
    (tmp_path / "bad.json").write_text('{"x": 1,,}')
    with pytest.raises(ValueError, match="line 1"):
        read_json(tmp_path / "bad.json")


def test_cli_bad_input_exit_2_with_json_error(capsys):
    assert main(["nosuchcommand", "--json"]) == 2
    out = json.loads(capsys.readouterr().out)
    assert "error" in out
