"""Fig. 2.23 / 2.24: upstroke peak von Mises stress of BTSCM456A (60 % of the cutoff) and
BTSCM354B (74 %). The cutoff is the yield stress, 45 MPa (Table 2.2's κ4 = 1/45 MPa,
App. C), so the seed values are 27.0 and 33.3 MPa. Eq. 2.2: the maximum over the solid
(here over the quadrature points of the final state). Held out.
"""
TITLE = "Fig. 2.23/2.24 — upstroke peak von Mises stress of BTSCM456A / 354B"


def rows(quick: bool = False) -> list[dict]:
    from examples._ccm import YIELD_PA, row, strokes
    out = []
    for preset, name, frac in (("btscm456a", "BTSCM456A", 0.60), ("btscm354b", "BTSCM354B", 0.74)):
        _, r = strokes(preset, quick)
        s = r.cases["upstroke"].peak_von_mises_pa / 1e6
        seed = frac * YIELD_PA / 1e6
        out.append(row(f"Fig. {'2.23' if preset == 'btscm456a' else '2.24'}",
                       f"{name} upstroke peak von Mises [held out]", round(seed, 2), s, "MPa",
                       f"workbench fe --preset {preset} --case upstroke --json",
                       rtol=0.15,
                       cause="" if abs(s / seed - 1) <= 0.15 else "peak stress is a local maximum; see decisions"))
    return out


if __name__ == "__main__":
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from examples._ccm import print_rows
    print_rows(rows())
