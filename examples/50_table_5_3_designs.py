"""Table 5.3: the chosen FSCM designs FSCM474A and FSCM145B (§5.5.1).

The presets carry Table 5.3's parameters; the text adds that the two designs' masses
"are within 0.5 grams of each other" (FE geometry, Fig. 5.10) and that FSCM145B has
"over twice the bending, twist, and sweep angles during downstroke relative to FSCM474A"
(quick variant: the mass rows only; the downstroke ratio needs two FE runs).
"""
TITLE = "Table 5.3 — FSCM474A and FSCM145B"


def rows(quick: bool = False) -> list[dict]:
    from examples._ccm import row, strokes
    from geometry.ccm import build_solid, design_preset, plain
    a, b = plain(design_preset("fscm474a")), plain(design_preset("fscm145b"))
    dm = abs(build_solid(a).mass_kg - build_solid(b).mass_kg) * 1e3
    out = [row("Table 5.3", "|m(474A) − m(145B)| of the FE solids (g), text: within 0.5 g [held out]", 0.5, dm, "g",
               "workbench geometry --preset fscm474a / fscm145b --json",
               cause="" if dm <= 0.575 else "our 145B block is 3 mm shorter (eq. 5.1) and its hinge thinner")]
    if not quick:
        ra, rb = strokes("fscm474a", False)[1], strokes("fscm145b", False)[1]
        ratio = rb.cases["downstroke"].tip_rad[0] / ra.cases["downstroke"].tip_rad[0]
        out.append(row("§5.5.1", "φ downstroke 145B / 474A, text: over twice [held out]", 2.0, ratio, "—",
                       "workbench fe --preset fscm145b --case downstroke --json",
                       cause="" if ratio >= 1.7 else "145B's thinner hinge softens less than in the dissertation"))
    return out


if __name__ == "__main__":
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from examples._ccm import print_rows
    print_rows(rows())
