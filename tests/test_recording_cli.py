"""`workbench fit` (SPEC §9) on a synthetic recording, and its bad-input handling."""
import json

import pytest

from geometry.wing import benchtop_markers, layout_from_rig
from solvers.identify.synthetic import default_driver, synthetic_benchtop
from solvers.kinematics.recording import write_c3d
from workbench.cli import main

RIG = {"schema": "rig/1", "kind": "benchtop",
       "spar": {"length_m": 0.5, "diameter_m": 0.004, "modulus_pa": 134e9, "density_kg_m3": 1600.0},
       "ccm": None, "markers": dict(benchtop_markers(0.5, None)), "gravity": [0, 0, 9.81]}


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("fit")
    lay = layout_from_rig(RIG)
    syn = synthetic_benchtop(lay, {"Es": 0.8 * 134e9, "beta_s": 6.8e-4}, driver=default_driver(5.3),
                             n_cycles=6, seed=5)
    write_c3d(syn.recording, d / "rec.c3d")
    (d / "rig.json").write_text(json.dumps(RIG))
    return d


def test_fit_json_contract(files, capsys):
    code = main(["fit", str(files / "rec.c3d"), "--rig", str(files / "rig.json"), "--json",
                 "--pop", "4", "--generations", "1", "--polish", "0", "--params", "Es"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0, out
    for k in ("rmse_pct_before", "rmse_pct_after", "params", "driver_rmse_deg", "cycles"):
        assert k in out
    assert out["cycles"] == 6
    assert out["rmse_pct_after"] <= out["rmse_pct_before"]
    assert set(out["params"]) == {"Es"}
    assert out["frequency_hz"] == pytest.approx(5.3, rel=0.01)


@pytest.mark.parametrize("argv, needle", [
    (["--params", "Es,wingspan"], "wingspan"),
    (["--params", "ks"], "needs a CCM"),
    (["--pop", "1"], "--pop"),
])
def test_fit_bad_input_exits_2(files, capsys, argv, needle):
    code = main(["fit", str(files / "rec.c3d"), "--rig", str(files / "rig.json"), "--json", *argv])
    out = json.loads(capsys.readouterr().out)
    assert code == 2 and needle in out["error"]


def test_fit_missing_files_exit_2(files, capsys):
    assert main(["fit", str(files / "nope.c3d"), "--rig", str(files / "rig.json"), "--json"]) == 2
    assert "does not exist" in json.loads(capsys.readouterr().out)["error"]
    bad = files / "badrig.json"
    bad.write_text(json.dumps({**RIG, "kind": "tunnel"}))
    assert main(["fit", str(files / "rec.c3d"), "--rig", str(bad), "--json"]) == 2
    assert "kind" in json.loads(capsys.readouterr().out)["error"]


def test_fit_free_flight_rig_names_what_is_supported(files, capsys):
    rig = files / "ffrig.json"
    rig.write_text(json.dumps({**RIG, "kind": "free_flight"}))
    assert main(["fit", str(files / "rec.c3d"), "--rig", str(rig), "--json"]) == 2
    err = json.loads(capsys.readouterr().out)["error"]
    assert "free_flight" in err and "benchtop" in err and "workbench flight" in err
