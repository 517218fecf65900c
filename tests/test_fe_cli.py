"""`workbench fe` / `workbench cj` command contract (SPEC §9)."""
import json

import pytest

from workbench.cli import main


def _run(capsys, argv):
    code = main(argv)
    out = capsys.readouterr().out.strip().splitlines()
    return code, json.loads(out[-1])


def test_bad_design_and_options_exit_2(capsys):
    code, obj = _run(capsys, ["fe", "--json", "--preset", "nosuch"])
    assert code == 2 and "preset" in obj["error"]
    code, obj = _run(capsys, ["fe", "--json", "--preset", "btscm456a", "--steps", "0"])
    assert code == 2 and "--steps" in obj["error"]
    code, obj = _run(capsys, ["cj", "--json", "btscm", "--phi-c", "84", "--phi-j", "121", "--rc", "9", "--rt", "3"])
    assert code == 2 and "rc" in obj["error"]


@pytest.mark.slow
def test_fe_command_reports_cases_mass_and_dofs(capsys):
    code, obj = _run(capsys, ["fe", "--json", "--preset", "btscm456a", "--mesh", "coarse", "--steps", "2",
                              "--case", "upstroke", "--bending", "0.1", "--sweep", "0"])
    assert code == 0, obj
    up = obj["cases"]["upstroke"]
    assert up["converged"] and up["tip_deg"]["phi"] > 0           # +Mx bends toward +phi
    assert len(up["curve"]) == 3 and up["curve"][-1][0] == pytest.approx(0.1)
    assert 3.0 < obj["mass_g"] < 15.0 and obj["dofs"] > 1000
