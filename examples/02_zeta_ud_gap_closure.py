"""§2.6 / Table 2.3–2.4: up/down bending ratio ζUD of BTSCM456A and BTSCM354B, and the
closing of 456A's contact gap in downstroke.

ζUD = φtip(upstroke) / |φtip(downstroke)| under App. A.2's strokes (±0.635 N·m bending with
+0.1 N·m sweep, SPEC §4). The designs were picked from Table 2.3's set with
7.5° ≤ φtip ≤ 15° and θtip ≤ −1° in upstroke, so those bounds are seed numbers too.
All rows are held out: no parameter was fitted on them (docs/decisions.md, issue 15).
"""
TITLE = "§2.6 — ζUD of BTSCM456A / BTSCM354B and 456A's gap closure"

CMD = "workbench fe --preset {p} --json"


def rows(quick: bool = False) -> list[dict]:
    from examples._ccm import deg, row, strokes
    out = []
    for preset, name, zeta_seed in (("btscm456a", "BTSCM456A", 1.24), ("btscm354b", "BTSCM354B", 1.86)):
        d, r = strokes(preset, quick)
        up, dn = r.cases["upstroke"], r.cases["downstroke"]
        zeta = up.tip_rad[0] / -dn.tip_rad[0]
        cause = ""
        if abs(zeta / zeta_seed - 1) > 0.15:
            cause = ("our CCM is stiffer than the dissertation's in upstroke (φtip below Table 2.3's 7.5° floor), "
                     "so the ratio is low; see the Table 5.4 stiffness rows")
        out.append(row("§2.6", f"ζUD {name} [held out]", zeta_seed, zeta, "—", CMD.format(p=preset),
                       rtol=0.15, cause=cause))
        phi_up, th_up = deg(up.tip_rad[0]), deg(up.tip_rad[1])
        out.append(row("Table 2.3", f"{name} upstroke φtip, selection floor 7.5° [held out]", 7.5, phi_up, "deg",
                       CMD.format(p=preset), cause="bound holds (≥ 7.5°)" if phi_up >= 7.5 else
                       "below the floor: our CCM is stiffer than the dissertation's at the same moment "
                       "(see the Table 5.4 stiffness rows)"))
        out.append(row("Table 2.3", f"{name} upstroke θtip, selection bound −1° [held out]", -1.0, th_up,
                       "deg", CMD.format(p=preset),
                       cause="bound holds (≤ −1°)" if th_up <= -1.0 else "twist coupling weaker than the bound"))
        if preset == "btscm456a":
            closed = 1.0 if dn.contact_nodes > 0 else 0.0
            out.append(row("§2.6", "BTSCM456A gap closes in downstroke (1 = contact) [held out]", 1.0, closed, "—",
                           CMD.format(p=preset), atol=0.0,
                           cause="" if closed else "the gap stays open at −0.635 N·m"))
    return out


if __name__ == "__main__":
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from examples._ccm import print_rows
    print_rows(rows())
