"""Table 2.2 / eq. 2.6–2.9: the objective scalings the BTSCM study normalises by.

κ4 = 1/45 MPa is App. C's yield stress (the cutoff); κ5 = 1/0.0145 kg is "the mass of a
block occupying the maximum volume allowed in the sleeve given a 2.5 inch (63.5 mm)
length" (§2.5). Both are recomputed from the material and the sleeve, not copied.
"""
TITLE = "Table 2.2 — objective normalisation (yield stress, sleeve block mass)"


def rows(quick: bool = False) -> list[dict]:
    from examples._ccm import row
    from geometry.ccm import DELRIN_DENSITY_KG_M3
    from solvers.fe.material import DELRIN_CURVE
    lw = 12.7e-3
    block_g = DELRIN_DENSITY_KG_M3 * lw * lw * 63.5e-3 * 1e3
    sig = max(s for _, s in DELRIN_CURVE) * 1e6   # the curve's plateau, App. C "yield stress"
    out = [row("Table 2.2", "1/κ5: Delrin block 12.7 × 12.7 × 63.5 mm (g)", 14.5, block_g, "g",
               "python examples/01_table_2_2_normalisation.py", rtol=0.01)]
    out.append(row("Table 2.2", "1/κ4: plateau of the Delrin curve = yield (MPa)", 45.0, sig / 1e6, "MPa",
                   "python examples/01_table_2_2_normalisation.py", rtol=0.01))
    return out


if __name__ == "__main__":
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from examples._ccm import print_rows
    print_rows(rows())
