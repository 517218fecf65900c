"""The FE study files (issue 17) pose the dissertation's problems: the objectives, penalties
and constraints of eq. 2.4-2.9 / Table 2.2 and eq. 5.2-5.8 / Table 5.2 (the same as the
stand-in study files, which the Table checks of test_study_configs pin), on the FE families,
screened on the coarse mesh and confirmed on the default mesh, sharing one cache."""
import json
from pathlib import Path

import pytest

from solvers.optimize import load_study

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("name, family, case, pop, gens", [("btscm", "btscm_fe", "upstroke", 100, 30),
                                                          ("fscm", "fscm_fe", "downstroke", 125, 37)])
def test_fe_study_file_is_the_dissertation_problem_on_the_fe(name, family, case, pop, gens):
    fe, archive = load_study(ROOT / "sessions" / f"{name}-fe.study.json")
    standin, _ = load_study(ROOT / "sessions" / f"{name}.study.json")
    assert fe.family == family and fe.objectives == standin.objectives and fe.linear == standin.linear
    assert fe.variables == standin.variables and fe.penalties == standin.penalties
    assert (fe.population, fe.generations) == (pop, gens)             # §2.6: 100 x 30; §5.5: 125 x 37
    assert fe.family_params["case"] == case and fe.family_params["moment_nm"] == 0.635
    # screening on the coarse mesh of the FE tests, confirmation on the mesher's default sizes
    assert {k: fe.family_params[k] for k in ("size_mm", "hinge_size_mm", "gap_size_mm")} == \
        {"size_mm": 4.0, "hinge_size_mm": 2.0, "gap_size_mm": 2.0}
    assert fe.confirm == {"family_params": {"size_mm": None, "hinge_size_mm": None, "gap_size_mm": None}}
    assert fe.surrogate["model"] == "gp" and fe.cache == "fe.cache.jsonl"
    assert archive.name == f"{name}-fe.archive.jsonl"
    assert "stand-in" not in json.loads((ROOT / "sessions" / f"{name}-fe.study.json").read_text())["description"]
