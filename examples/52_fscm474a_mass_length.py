"""§5.6.1: FSCM474A as made weighed 7.4 g and was 5.1 cm (2 in) long.

Mass: the solid with the Ø3.96 mm spar bores (LES diameter, SPEC §2) in both end regions
and the end taper whose end-face side (7.32 mm) was fitted ONCE to this 7.4 g [fit]; the
§5.3 FE geometry without them is reported beside it. Length: eq. 5.1 (held out; the text
rounds it to "5.1 cm (2 in)").
"""
TITLE = "§5.6.1 — FSCM474A mass and length as made"


def rows(quick: bool = False) -> list[dict]:
    from examples._ccm import row
    from geometry.ccm import build_solid, design_preset, plain
    d = design_preset("fscm474a")
    made = build_solid(d).mass_kg * 1e3
    fe = build_solid(plain(d)).mass_kg * 1e3
    cmd = "workbench geometry --preset fscm474a --json"
    return [
        row("§5.6.1", "FSCM474A mass as made (g) [fit: end taper]", 7.4, made, "g", cmd, rtol=0.10),
        row("§5.6.1", "FSCM474A mass of the §5.3 FE solid, no bores/taper (g)", 7.4, fe, "g", cmd,
            cause="the FE geometry has no spar bores and no end taper (§5.6.1 added them to the part)"),
        row("§5.6.1", "FSCM474A length eq. 5.1 (mm) [held out]", 51.0, d.length_m * 1e3, "mm", cmd, rtol=0.10),
    ]


if __name__ == "__main__":
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from examples._ccm import print_rows
    print_rows(rows())
