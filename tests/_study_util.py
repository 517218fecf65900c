"""Helpers shared by the study tests (not a test module)."""
from __future__ import annotations

import json
from pathlib import Path


def zdt1_doc(archive: str = "z.archive.jsonl", n_var: int = 3, pop: int = 12, gens: int = 4, seed: int = 5,
             **extra) -> dict:
    doc = {"schema": "study/1", "name": "z", "family": "zdt1",
           "variables": [{"name": f"x{i + 1}", "lower": 0, "upper": 1} for i in range(n_var)],
           "objectives": [{"output": "f1"}, {"output": "f2"}],
           "budget": {"population": pop, "generations": gens}, "convergence": None,
           "seed": seed, "archive": archive}
    doc.update(extra)
    return doc


def write_study(folder: Path, doc: dict, name: str = "z.study.json") -> Path:
    p = Path(folder) / name
    p.write_text(json.dumps(doc))
    return p


def strip_times(records):
    """Records without the wall-clock fields (the only ones allowed to differ between runs)."""
    return [{k: v for k, v in r.items() if k not in ("time_s", "finished_utc")} for r in records]
