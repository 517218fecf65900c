"""Generate the example CCM benchtop rig and recording for `workbench diagnose` (run once; output committed).

    python scripts/make_diagnose_example.py [--out sessions]

The recording is synthetic (solvers.identify.cases.make_case): the CSA-40
benchtop of §3.6 (0.5 m Ø4 mm LES, CCM at 40 %, five spar markers, the driver
marker S020 on the driver arm), 4.3 Hz, 400 Hz sampling, 0.9 mm marker noise,
5 % dropouts, 6 cycles, from the DSNM with a *concealed* aerodynamic drag on
the spar (Cd = 2.5) and a CJ stiffer than the rig file says (kφφ 1.9 instead of
1.7 N·m/rad). The rig file states only the nominal values, so

    workbench diagnose sessions/benchtop-ccm-recording.c3d --rig sessions/benchtop-ccm-rig.json

has an omitted effect to find (and a parameter to re-tune).
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

from solvers.identify.cases import EXAMPLE_CONCEALED as CONCEALED  # noqa: E402
from solvers.identify.cases import EXAMPLE_MIS_SET as MIS_SET  # noqa: E402
from solvers.identify.cases import make_case  # noqa: E402
from solvers.kinematics.recording import write_c3d  # noqa: E402
from solvers.kinematics.rig import write_rig  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(Path(__file__).resolve().parents[1] / "sessions"))
    ap.add_argument("--cycles", type=int, default=6)
    a = ap.parse_args(argv)
    out = Path(a.out)
    case = make_case("diagnose-example", CONCEALED, MIS_SET, n_cycles=a.cycles, seed=2027, dropout=0.05)
    write_rig(case.rig, out / "benchtop-ccm-rig.json")
    write_c3d(case.recording, out / "benchtop-ccm-recording.c3d", units="mm")
    print(f"wrote {out / 'benchtop-ccm-rig.json'} and {out / 'benchtop-ccm-recording.c3d'} "
          f"({case.recording.n_frames} frames, {len(case.recording.labels)} markers; concealed {CONCEALED}, "
          f"mis-set {MIS_SET})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
