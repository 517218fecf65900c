"""`workbench geometry` (SPEC §9): one JSON object, exit codes, export."""
import json
import math

import pytest
import trimesh

from workbench.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr().out.strip().splitlines()
    return code, json.loads(out[-1])


def test_preset_fscm474a_json_fields(capsys):
    code, obj = run(capsys, "geometry", "--preset", "fscm474a", "--json")
    assert code == 0
    assert set(obj) >= {"length_mm", "mass_g", "volume_mm3", "watertight", "params"}
    assert 45 <= obj["length_mm"] <= 52 and 6 <= obj["mass_g"] <= 11
    assert obj["watertight"] is True
    assert obj["mass_g"] == pytest.approx(obj["volume_mm3"] * 1.42e-3)
    p = obj["params"]
    assert (p["kind"], p["phi_c_deg"], p["phi_j_deg"], p["theta_a_deg"], p["rc_mm"], p["rt_mm"]) == \
        ("fscm", 66.0, 105.0, 120.0, 3.6, 3.6)


def test_explicit_parameters_equal_preset(capsys):
    _, a = run(capsys, "geometry", "--preset", "btscm354b", "--json")
    _, b = run(capsys, "geometry", "btscm", "--phi-c", "74.2", "--phi-j", "116.6", "--rc", "3.5", "--rt", "3.2",
               "--json")
    assert b["volume_mm3"] == pytest.approx(a["volume_mm3"], rel=1e-12)
    l_hand = (2 * 5.1 * math.sin(math.radians(116.6)) + 6 * abs(math.cos(math.radians(74.2)))
              + 12.7 * abs(math.cos(math.radians(116.6))) + 31.75)
    assert b["length_mm"] == pytest.approx(l_hand)


@pytest.mark.parametrize("argv,text", [
    (["fscm", "--phi-c", "66", "--phi-j", "105", "--rc", "3.6", "--rt", "3.6"], "--theta-a"),
    (["btscm", "--phi-c", "20", "--phi-j", "105", "--rc", "3.6", "--rt", "3.6"], "phi_c = 20"),
    (["btscm", "--phi-c", "nan", "--phi-j", "105", "--rc", "3.6", "--rt", "3.6"], "phi_c"),
    (["--preset", "fscm474a", "--rc", "3"], "cannot be combined"),
    (["--preset", "nope"], "preset"),
    ([], "a design is required"),
    (["--preset", "fscm474a", "--export", "x.obj"], "extension"),
])
def test_bad_input_exit_2_with_error(capsys, argv, text):
    code, obj = run(capsys, "geometry", *argv, "--json")
    assert code == 2 and text in obj["error"]


def test_export_writes_a_readable_file(capsys, tmp_path):
    f = tmp_path / "fscm.glb"
    code, obj = run(capsys, "geometry", "--preset", "fscm474a", "--export", str(f), "--json")
    assert code == 0 and f.exists()
    m = trimesh.load(f, force="mesh")
    assert abs(m.volume) * 1e9 == pytest.approx(obj["volume_mm3"], rel=1e-4)
