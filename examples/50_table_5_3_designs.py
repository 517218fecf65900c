"""Table 5.3: the chosen FSCM designs FSCM474A and FSCM145B (§5.5.1).

The presets carry Table 5.3's parameters; the text adds that the two designs' masses
"are within 0.5 grams of each other" (FE geometry, Fig. 5.10) and that FSCM145B has
"over twice the bending, twist, and sweep angles during downstroke relative to FSCM474A"
(full variant only: the downstroke ratio). Held out as well: the selection windows of §5.5.1
that the two designs were picked from, on the downstroke stroke (−0.635 N·m bending, +0.1 N·m
sweep, App. A.2): Set A (FSCM474A) "between 2 and 2.5 degrees of forward sweep" with peak stress
≤ 60 % of the cutoff (= the 45 MPa yield, §5.4), Set B (FSCM145B) 5–5.5° with ≤ 75 %. They are
an independent check of Table 5.4's stiffness: the seed's own CJ (Table 5.4, SPEC §5 law) gives
ψ = (0.1 − kψφ·0.635/kφφ)/kψψ = −2.24° for FSCM474A, inside Set A (decisions.md, "CCM geometry
against the text (issue 15, session 7)").
"""
TITLE = "Table 5.3 — FSCM474A and FSCM145B"


def rows(quick: bool = False) -> list[dict]:
    import math

    from examples._ccm import row, strokes
    from geometry.ccm import build_solid, design_preset, plain
    a, b = plain(design_preset("fscm474a")), plain(design_preset("fscm145b"))
    dm = abs(build_solid(a).mass_kg - build_solid(b).mass_kg) * 1e3
    out = [row("Table 5.3", "|m(474A) − m(145B)| of the FE solids (g), text: within 0.5 g [held out]", 0.5, dm, "g",
               "workbench geometry --preset fscm474a / fscm145b --json",
               cause="" if dm <= 0.575 else "our 145B block is 3 mm shorter (eq. 5.1) and its hinge thinner")]
    ra, rb = strokes("fscm474a", quick)[1], strokes("fscm145b", quick)[1]
    cmd = "workbench fe --preset {} --case downstroke --json"
    stiff = ("our FSCM rotates less at equal or higher peak stress (the Table 5.4 stiffness gap, "
             "decisions.md 'CCM geometry against the text (issue 15, session 7)')")
    for name, r, window, smax in (("FSCM474A", ra, (2.0, 2.5), 0.60), ("FSCM145B", rb, (5.0, 5.5), 0.75)):
        c = r.cases["downstroke"]
        fwd = -math.degrees(float(c.tip_rad[2]))
        mid = 0.5 * sum(window)
        out.append(row("§5.5.1", f"{name} downstroke forward sweep −ψ (deg), Set {'A' if smax < 0.7 else 'B'} "
                       f"window {window[0]:g}–{window[1]:g}° [held out]", mid, fwd, "deg",
                       cmd.format(name.lower()), cause="" if window[0] <= fwd <= window[1] else stiff))
        svm = 100.0 * float(c.peak_von_mises_pa) / 45e6
        out.append(row("§5.5.1", f"{name} downstroke peak von Mises (% of the 45 MPa cutoff), window ≤ "
                       f"{100 * smax:g} % [held out]", 100 * smax, svm, "%", cmd.format(name.lower()),
                       cause="" if svm <= 100 * smax else "above the set's stress window: " + stiff))
    if not quick:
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
