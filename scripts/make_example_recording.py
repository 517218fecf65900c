"""Generate the example benchtop rig and recording in sessions/ (run once; output committed).

    python scripts/make_example_recording.py [--out sessions]

The recording is synthetic (the real Morpheus-lab data are not public): the DSNM
benchtop solid-spar rig of §3.6 (0.5 m, Ø4 mm LES, 23 spar markers 20 mm apart
from the tip, 5.3 Hz) with the *true* spar modulus 80 % of nominal and βs =
6.8e-4 s (Table 3.4's tuned values), sampled at 400 Hz with 0.9 mm marker
noise, 1 % dropouts and 0.5 % cycle-to-cycle frequency jitter, 8 cycles.
The rig file states the nominal values (134 GPa, βs 1e-3 s), so
``workbench fit sessions/benchtop-recording.c3d --rig sessions/benchtop-rig.json``
has something to find.
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from geometry.wing import benchtop_markers, layout_from_rig  # noqa: E402
from solvers.identify.synthetic import default_driver, synthetic_benchtop  # noqa: E402
from solvers.kinematics.recording import write_c3d  # noqa: E402
from solvers.kinematics.rig import parse_rig, write_rig  # noqa: E402

E_NOMINAL = 134e9


def rig_dict() -> dict:
    return {
        "schema": "rig/1", "kind": "benchtop", "name": "benchtop solid spar (synthetic example)",
        "spar": {"length_m": 0.5, "diameter_m": 0.004, "modulus_pa": E_NOMINAL, "density_kg_m3": 1600.0,
                 "beta_s": 1.0e-3},
        "ccm": None,
        "markers": dict(benchtop_markers(0.5, None)),
        "gravity": [0.0, 0.0, 9.81],
        "sample_rate_hz": 400.0,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(Path(__file__).resolve().parents[1] / "sessions"))
    ap.add_argument("--cycles", type=int, default=8)
    a = ap.parse_args(argv)
    out = Path(a.out)
    rig = parse_rig(rig_dict())
    layout = layout_from_rig(rig.to_dict())
    truth = {"Es": 0.8 * E_NOMINAL, "beta_s": 6.8e-4}
    syn = synthetic_benchtop(layout, truth, driver=default_driver(5.3), n_cycles=a.cycles, noise_m=0.9e-3,
                             dropout=0.01, jitter=0.005, seed=2026)
    write_rig(rig, out / "benchtop-rig.json")
    write_c3d(syn.recording, out / "benchtop-recording.c3d", units="mm")
    print(f"wrote {out / 'benchtop-rig.json'} and {out / 'benchtop-recording.c3d'} "
          f"({syn.recording.n_frames} frames, {len(syn.recording.labels)} markers; truth {truth})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
