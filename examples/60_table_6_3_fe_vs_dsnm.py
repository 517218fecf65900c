"""Table 6.3 — wing FE against the DSNM on the benchtop (solid spar, CSA-40) and their run times.

The seed compares each model with the benchtop recording: solid tip RMSE DSNM 1.7 %, FEA 2.4 %; CSA-40
CCM bending RMSE 1.4° / 1.7°, tip RMSE 2.8 % / 3.6 %; run time 1.0 / 12.8 min (solid) and 1.5 / 314 min
(CSA-40). The recording is not in the text, but RMSE over the same samples is a norm, so the distance
between the two models is bounded by the triangle inequality: |a − b| ≤ d(FE, DSNM) ≤ a + b. Rows:
our FE-vs-DSNM distance (same layout, driver, cycles; last cycle) against the seed's upper bound a + b
(tolerance: ours ≤ a + b, written as seed = (a + b)/2, atol = (a + b)/2), and the run-time ratio FE/DSNM
(CPU seconds, reported only: a benchmark, not a test).
quick=True: 3 cycles, 100 samples per cycle; quick=False: 6 cycles.
"""
from __future__ import annotations

TITLE = "Table 6.3 — wing FE vs DSNM (benchtop solid spar and CSA-40)"


def rows(quick: bool = False) -> list[dict]:
    import time
    from examples._wingfe import row
    from geometry.wing import layout_preset
    from solvers.wingfe import WingFEOptions, compare_with_dsnm, simulate
    cycles = 3 if quick else 6
    opt = WingFEOptions(samples_per_cycle=100) if quick else WingFEOptions()
    out = []
    for preset, label, tip_ab, bend_ab, t_ratio in (("benchtop-solid", "Solid", (1.7, 2.4), None, 12.8 / 1.0),
                                                   ("csa-40", "CSA-40", (2.8, 3.6), (1.4, 1.7), 314 / 1.5)):
        lay = layout_preset(preset)
        t0 = time.process_time()
        fe = simulate(lay, cycles=cycles, options=opt)
        t_fe = time.process_time() - t0
        t0 = time.process_time()
        c = compare_with_dsnm(lay, cycles=cycles, options=opt, fe_result=fe)
        t_d = time.process_time() - t0
        cmd = f"workbench wingfe --preset {preset} --compare-dsnm --json"
        ub = sum(tip_ab)
        out.append(row("Table 6.3", f"{label}: tip marker RMSE, wing FE vs DSNM (≤ {tip_ab[0]} + {tip_ab[1]} %)",
                       round(ub / 2, 3), c.tip_marker_rmse_pct, "% of R", cmd,
                       "seed column is the midpoint of the admissible [0, a + b]; ours is a distance between two "
                       "untuned models built from the same parameters", atol=ub / 2))
        if bend_ab:
            ub = sum(bend_ab)
            out.append(row("Table 6.3", f"{label}: CCM bending RMSE, wing FE vs DSNM (≤ {bend_ab[0]} + {bend_ab[1]}°)",
                           round(ub / 2, 3), c.cj_bending_rmse_deg, "°", cmd,
                           "seed column is the midpoint of the admissible [0, a + b]", atol=ub / 2))
        out.append(row("Table 6.3", f"{label}: run time ratio wing FE / DSNM", round(t_ratio, 1), t_fe / max(t_d, 1e-9),
                       "", cmd, "our beam FE (own co-rotational beams, no solid CCM) vs COMSOL with the solid CCM; "
                       "CPU seconds in one run, reported not enforced"))
    return out


if __name__ == "__main__":
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from examples._wingfe import print_table
    print_table(rows(quick="--quick" in sys.argv))
