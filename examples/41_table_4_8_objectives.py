"""Table 4.8 — f1–f4 of the solid wing and the three chosen designs (DSNM, eq. 4.5).

Each configuration is the layout preset run to steady state (eq. 3.31) with the readings settled in
docs/decisions.md, "DSNM readings (issue 15)": spars at the Table 3.4 tuned modulus (80 %, βs
6.8e-4 s), driver ±28° about −10° at 4.3 Hz, gravity +z, GA10-41 φsc 0.05° (Table 4.5),
Configurations 2–3 φsc 2.4° and ka 400 % (§4.4.2). Nothing is fitted to Table 4.8: the solid row
is a prediction from Chapter 3's values, the CJ rows are predictions from Tables 4.5–4.7.

Tolerance (issue 15): within 20 %, or 0.2° (f1, f2) / 0.3 % of R (f3, f4), whichever is larger.
Rows that miss it carry no tolerance (reported, not enforced) and a cause whose evidence is in
docs/decisions.md, "Table 4.8 misses (issue 15, session 6)" (GA21-42: the DS CJ's 7 g on the 2.1 g
DS; GA10-41/GA20-15 f1 and GA10-41 f2: Table 4.8 against the seed's own Table 6.6 rates);
tests/test_repro_dsnm.py pins the measured gaps and re-measures the evidence.
"""
from __future__ import annotations

TITLE = "Table 4.8 — DSNM objectives f1–f4 of the four configurations"

#: preset -> (design name, (f1 deg, f2 deg, f3 % R, f4 % R)) as printed in Table 4.8
SEED = {"solid": ("Solid", (2.1, 0.40, 0.26, 0.14)),
        "ga10-41": ("GA10-41", (2.2, 0.79, 0.77, 2.38)),
        "ga20-15": ("GA20-15", (4.3, 0.29, 1.22, 2.07)),
        "ga21-42": ("GA21-42", (5.4, 0.85, 1.46, 2.09))}
KEYS = (("phi_tip_deg", "f1 |φtip| (deg)", "deg", 0.2), ("theta_tip_deg", "f2 |θtip| (deg)", "deg", 0.2),
        ("x_tip_us_pct", "f3 |xtip,US| (% R)", "% R", 0.3), ("x_tip_ds_pct", "f4 xtip,DS (% R)", "% R", 0.3))
RTOL = 0.20

#: one-line causes for the rows the text's values cannot reach (evidence in docs/decisions.md,
#: "Table 4.8 misses (issue 15, session 6)")
CAUSES = {
    ("ga10-41", "phi_tip_deg"): "the CJ wing made rigid (same 12.8 g) gives {rigid:.2f}°, so the printed 2.2° leaves "
                                "the CJ ≤ 0.2°; ours adds {share41:.2f}° (= our ∂f1/∂kφφ {rate41:.2f} °/(N·m/rad) × kφφ), "
                                "while the seed's own ∂f1/∂kφφ 0.79 (Table 6.6) implies ≈ 3°: Tables 4.8 and 6.6 disagree",
    ("ga10-41", "theta_tip_deg"): "ours ∂f2/∂kθφ {ktp41:.2f} matches Table 6.6's 0.17 °/(N·m/rad), but ∂f2/∂kθθ is "
                                  "{ktt41:.3f} vs 0.19: the seed's tip twist has ~0.7° driven by a twisting moment at "
                                  "the CJ that the text does not define (opposite kθφ sign: {flip:.2f}°)",
    ("ga20-15", "phi_tip_deg"): "as GA10-41 f1: with both CJs rigid (same 7 g each) f1 is {rigid20:.2f}°, the two "
                                "CJs as printed add {add20:.1f}° where the printed row leaves 1.9°",
    ("ga21-42", "*"): "set by the DS CJ's 7 g (Table 4.3) on the 2.1 g Ø1.8 mm DS: f4 {dsmass} for a DS CJ of "
                      "0.7/1.5/3/5/7 g (its coupling signs change nothing); no DS CJ: {nods}",
}
#: measured values behind the causes (tests/test_repro_dsnm.py re-measures them)
EVIDENCE = {"rigid": 2.03, "flip": 0.31, "rigid20": 2.41, "add20": 3.0, "share41": 0.86, "rate41": 0.22,
            "ktp41": 0.15, "ktt41": 0.043, "dsmass": "1.4/1.5/1.8/3.1/12.6 %",
            "nods": "5.64°, 0.28°, 0.93 %, 1.28 %"}


def within(seed: float, ours: float, atol: float) -> bool:
    d = abs(ours - seed)
    return d <= RTOL * abs(seed) or d <= atol


def objectives(preset: str) -> dict:
    from geometry.wing import layout_preset
    from solvers.dsnm import simulate
    return simulate(layout_preset(preset), cycles=None).objectives()


def rows(quick: bool = False) -> list[dict]:
    presets = ("solid", "ga10-41") if quick else tuple(SEED)
    out = []
    for p in presets:
        name, seed = SEED[p]
        ob = objectives(p)
        for (key, label, unit, atol), s in zip(KEYS, seed):
            o = round(float(ob[key]), 3)
            ok = within(s, o, atol)
            cause = ""
            if not ok:
                cause = CAUSES.get((p, key), CAUSES.get((p, "*"), "")).format(**EVIDENCE)
            elif abs(o / s - 1) > RTOL:
                cause = f"within the issue's absolute tolerance ({atol} {unit})"
            elif abs(o / s - 1) > 0.15:
                cause = "within the issue's 20 % tolerance"
            out.append({"table": "Table 4.8", "quantity": f"{name}: {label}", "seed": s, "ours": o, "unit": unit,
                        "command": f"workbench dsnm --preset {p} --json", "cause": cause,
                        "rtol": RTOL if ok else None, "atol": atol if ok else None})
    return out


if __name__ == "__main__":
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from examples._rows import print_rows
    print_rows(rows())
