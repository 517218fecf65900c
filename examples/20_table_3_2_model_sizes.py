"""Table 3.2 — sizes of the §3.5 example models (links, state variables, constraints, DOF).

Counting as the dissertation does (Table 3.2 / 4.2): links include the clamped body; 13 states a
link; constraints include the body clamp and the prescribed driver angle; DOF = 6·links −
constraints. Cases: one CJ at 40 % of the LES with 3R spar joints, LES only (Cases A–E); the same
with the diagonal spar (Case F); two CJs in the LES (rigid between them) and one in the DS (Case G).
"""
from __future__ import annotations

TITLE = "Table 3.2 — model sizes of the §3.5 cases (links, states, constraints, DOF)"

#: (case label, seed links, states, constraints, DOF)
SEED = (("Cases A–E (1 CJ, LES only)", 9, 117, 33, 21),
        ("Case F (1 CJ, LES + DS)", 13, 169, 50, 28),
        ("Case G (2 CJs LES + 1 DS)", 18, 234, 65, 43))


def _layouts():
    from geometry.wing import CJPlacement, WingLayout, les_frac_from_half_span_pct, ds_frac_from_tip_pct
    from geometry.joint import CompliantJoint, ks_matrix
    import math
    cj = CompliantJoint(ks_matrix(2.3, 7.0, 11.2), ka_rel=3.22, phi_sc_rad=math.radians(-5.0), beta_s=0.0014,
                        mass_kg=0.007, length_m=0.0508)
    base = WingLayout()
    les_only = WingLayout(kind="benchtop", les=base.les, ds=None, placements=(CJPlacement("les", 0.40, cj),),
                          shoulder_length_m=base.shoulder_length_m, shoulder_mass_kg=base.shoulder_mass_kg)
    full = WingLayout(kind="full", placements=(CJPlacement("les", 0.40, cj),))
    g = WingLayout(kind="full", placements=(CJPlacement("les", les_frac_from_half_span_pct(45.0), cj),
                                            CJPlacement("les", les_frac_from_half_span_pct(55.0), cj),
                                            CJPlacement("ds", ds_frac_from_tip_pct(50.0), cj)))
    return les_only, full, g


def rows(quick: bool = False) -> list[dict]:
    from solvers.dsnm import build_model
    out = []
    for (label, *seed), lay in zip(SEED, _layouts()):
        m = build_model(lay)
        ours = (m.n_links, m.n_states, m.n_constraints, m.dof)
        for name, s, o in zip(("links", "state variables", "constraints", "DOF"), seed, ours):
            cause = ""
            if lay.kind == "full" and s != o:
                cause = ("our LES–DS collar has 4 rows (two dot-1, two dot-2, decisions.md); the seed's counts "
                         "imply 5; the text names only three (two dot-1, one dot-2)")
            out.append({"table": "Table 3.2", "quantity": f"{label}: {name}", "seed": s, "ours": o, "unit": "",
                        "command": "python -m examples.20_table_3_2_model_sizes", "cause": cause,
                        "rtol": 0.0, "atol": 0.0 if lay.kind != "full" else 1.0})
    return out


if __name__ == "__main__":
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from examples._rows import print_rows
    print_rows(rows())
