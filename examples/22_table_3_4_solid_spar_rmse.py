"""Table 3.4 — solid-spar benchtop: marker RMSE (eq. 3.34) of a rigid spar, the nominal spar and the
GA-tuned spar, and the driver RMSE, scored on the example recording in sessions/.

The Morpheus-lab recording is not public: sessions/benchtop-recording.c3d is synthetic
(scripts/make_example_recording.py: the DSNM benchtop rig with the *tuned* Table 3.4 spar, Es 80 %,
βs 6.8e-4 s, 0.9 mm marker noise, 5.3 Hz), so the GA row is scored at the generator's own values
and sits at the noise floor; the rigid and nominal rows measure how far a rigid / nominal spar is
from that wing. Each row is one forward DSNM run driven by the recording's Fourier driver.
"""
from __future__ import annotations

from pathlib import Path

TITLE = "Table 3.4 — solid spar: rigid, nominal and tuned spar against the example recording"

ROOT = Path(__file__).resolve().parents[1]
CMD = ("workbench fit sessions/benchtop-recording.c3d --rig sessions/benchtop-rig.json --json "
       "(rows: python -m examples.22_table_3_4_solid_spar_rmse)")
_SYN = "the recording is synthetic, made with the tuned spar (real data not public)"


def rows(quick: bool = False) -> list[dict]:
    from geometry.wing import layout_from_rig
    from solvers.identify import dsnm_model, evaluate
    from solvers.kinematics import cycle_average_for_rig, read_recording, read_rig
    rig = read_rig(ROOT / "sessions" / "benchtop-rig.json")
    ca = cycle_average_for_rig(read_recording(ROOT / "sessions" / "benchtop-recording.c3d"), rig)
    lay = layout_from_rig(rig.to_dict())
    E0 = lay.les.modulus_pa
    cases = (("rigid spar", False, {}, 2.5),
             ("nominal spar (Es 100 %, βs 1.0e-3 s)", True, {"Es": E0, "beta_s": 1.0e-3}, 1.2),
             ("GA spar (Es 80 %, βs 6.8e-4 s)", True, {"Es": 0.8 * E0, "beta_s": 6.8e-4}, 0.9))
    out = []
    drv = None
    for label, flex, params, seed in cases:
        rep = evaluate(ca, dsnm_model(lay, ca, spar_flex=flex, max_cycles=8 if quick else 12), params)
        r = round(float(rep.rmse_pct_after), 3)
        cause = ""
        if abs(r / seed - 1) > 0.15:
            cause = (_SYN + "; the GA row is the noise floor" if "GA" in label else
                     _SYN + f"; the {label.split(' (')[0]} is scored against that wing, not the experiment")
        out.append({"table": "Table 3.4", "quantity": f"marker RMSE, {label}", "seed": seed, "ours": r,
                    "unit": "% of half span", "command": CMD, "cause": cause})
        drv = rep.driver_rmse_deg
    out.append({"table": "Table 3.4", "quantity": "driver RMSE (tuned spar)", "seed": 0.67,
                "ours": round(float(drv), 3), "unit": "deg", "command": CMD,
                "cause": "" if abs(drv / 0.67 - 1) <= 0.15 else _SYN + "; the driver angle from the wing-root and "
                "first spar markers as in §3.7.1, so it reflects that wing's root bending, not the real rig's"})
    return out


if __name__ == "__main__":
    import sys
    sys.path.insert(0, str(ROOT))
    from examples._rows import print_rows
    print_rows(rows())
