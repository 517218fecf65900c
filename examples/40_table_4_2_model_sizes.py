"""Table 4.2 — optimisation configurations: links and DOF, and the added CJ mass.

Counting as Table 3.2 (links with the clamped body; DOF = 6·links − constraints, the driver angle a
constraint). The printed Solid (5–9) and Configuration 1 (9–21) counts are those of the LES alone
(the LES with 3R joints, as in Table 3.2's Cases A–E; §4.4.1 gives 13 links for Configuration 1's
full wing); Configurations 2 (14–31) and 3 (18–43) count the whole wing. Added mass: the CJs'
mass over the ornithopter's (Table 4.3 notes the CJ mass as a percentage of the base ornithopter).
"""
from __future__ import annotations

TITLE = "Table 4.2 — configurations: links, DOF, added CJ mass"

#: preset, label, seed links, seed DOF, seed added mass %, counted on the LES alone
SEED = (("solid", "Solid", 5, 9, 0.0, True), ("ga10-41", "Configuration 1 (GA10-41)", 9, 21, 5.3, True),
        ("ga20-15", "Configuration 2 (GA20-15)", 14, 31, 5.8, False),
        ("ga21-42", "Configuration 3 (GA21-42)", 18, 43, 8.8, False))

_COLLAR = ("our LES–DS collar has 4 rows (two dot-1, two dot-2; decisions.md); the printed DS counts imply 5 "
           "(Table 3.2 too); the text names three")


def _les_only(lay):
    from dataclasses import replace
    return replace(lay, kind="benchtop", ds=None, markers=())


def rows(quick: bool = False) -> list[dict]:
    from geometry.wing import layout_preset
    from solvers.dsnm import build_model
    out = []
    for preset, label, s_links, s_dof, s_mass, les_only in SEED:
        lay = layout_preset(preset)
        m = build_model(_les_only(lay) if les_only else lay)
        cmd = f"workbench dsnm --preset {preset} --cycles 1 --json"
        where = " (LES alone)" if les_only else " (whole wing)"
        for q, s, o in (("links", s_links, m.n_links), ("DOF", s_dof, m.dof)):
            out.append({"table": "Table 4.2", "quantity": f"{label}: {q}{where}", "seed": s, "ours": o, "unit": "",
                        "command": cmd, "cause": "" if s == o else _COLLAR, "rtol": 0.0,
                        "atol": 0.0 if les_only else 1.0})
        # added mass: CJ mass over the model ornithopter (body + tail + both wings' spars and shoulders,
        # 429 g); the printed percentages divide by ~480 g (25.6 g / 5.3 %, 28 g / 5.8 %, 42 g / 8.8 %)
        m_orn = lay.body_mass_kg + lay.tail_mass_kg + 2 * (lay.les.mass_kg + lay.ds.mass_kg + lay.shoulder_mass_kg)
        added = 100 * 2 * lay.cj_mass_kg / m_orn
        out.append({"table": "Table 4.2", "quantity": f"{label}: added CJ mass (both wings)", "seed": s_mass,
                    "ours": round(added, 2), "unit": "% of ornithopter", "command": cmd,
                    "cause": "", "rtol": 0.15, "atol": 0.0})
    return out


if __name__ == "__main__":
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from examples._rows import print_rows
    print_rows(rows())
