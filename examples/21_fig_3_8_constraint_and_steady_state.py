"""Fig. 3.8 and §3.4.2 — constraint errors with and without stabilisation; cycles to steady state.

Fig. 3.8: a one-CJ LES (no DS) over 100 cycles: with Baumgarte stabilisation max |Φ| and max |Φ̇|
stay below 1e-4; without it |Φ| passes 1e-4 within 2 cycles and |Φ̇| within 25. Ours: the §3.5.1
Case B model (CJ at 40 %, ka 322 %, φsc −1°, rigid spar: "one degree of freedom"), both runs at
rtol 1e-5 (the drift rate of the unstabilised run is set by the integrator's local error; the
dissertation's ode15s settings are not given). §3.4.2: "converged to the 0.5 mm threshold within around 5 cycles".
"""
from __future__ import annotations

import math

import numpy as np

TITLE = "Fig. 3.8 / §3.4.2 — constraint error and steady state"


def _case_b():
    from geometry.joint import CompliantJoint, ks_matrix
    from geometry.wing import CJPlacement, WingLayout
    c = CompliantJoint(ks_matrix(2.3, 7.0, 11.2), ka_rel=3.22, phi_sc_rad=math.radians(-1.0), beta_s=0.0014,
                       mass_kg=0.007, length_m=0.0508)
    base = WingLayout()
    return WingLayout(kind="benchtop", les=base.les, ds=None, placements=(CJPlacement("les", 0.40, c),),
                      shoulder_length_m=base.shoulder_length_m, shoulder_mass_kg=base.shoulder_mass_kg)


def _first_cycle_above(err: np.ndarray, spc: int, limit: float = 1e-4) -> int | None:
    idx = np.flatnonzero(err > limit)
    return None if not len(idx) else int(idx[0] // spc) + 1


def rows(quick: bool = False) -> list[dict]:
    from geometry.wing import layout_preset
    from solvers.dsnm import build_model, simulate
    n = 30 if quick else 100
    spc = 50
    lay = _case_b()
    on = simulate(build_model(lay, spar_flex=False), cycles=n, rtol=1e-5, atol=1e-7, samples_per_cycle=spc)
    off = simulate(build_model(lay, spar_flex=False), cycles=n, stabilize=False, rtol=1e-5, atol=1e-7,
                   samples_per_cycle=spc)
    cmd = "python -m examples.21_fig_3_8_constraint_and_steady_state"
    yes = lambda b: "yes" if b else "no"  # noqa: E731
    out = [
        {"table": "Fig. 3.8", "quantity": f"stabilised: max |Φ| < 1e-4 over {n} cycles", "seed": "yes",
         "ours": yes(on.max_constraint_error < 1e-4), "unit": "", "command": cmd, "cause": "", "rtol": 0.0},
        {"table": "Fig. 3.8", "quantity": f"stabilised: max |Φ̇| < 1e-4 over {n} cycles", "seed": "yes",
         "ours": yes(on.max_velocity_error < 1e-4), "unit": "", "command": cmd, "cause": "", "rtol": 0.0},
    ]
    c_pos = _first_cycle_above(off.constraint_error, spc)
    c_vel = _first_cycle_above(off.velocity_error, spc)
    out.append({"table": "Fig. 3.8", "quantity": "unstabilised: cycle in which |Φ| passes 1e-4", "seed": 2,
                "ours": c_pos if c_pos is not None else f"> {n}", "unit": "cycles", "command": cmd,
                "cause": "" if c_pos is not None and abs(c_pos - 2) <= 0.3 * 2 else
                "the drift rate is set by the integrator's local error (ode15s settings not given; ours "
                "rtol 1e-5)", "rtol": None})
    out.append({"table": "Fig. 3.8", "quantity": "unstabilised: cycle in which |Φ̇| passes 1e-4", "seed": 25,
                "ours": c_vel if c_vel is not None else f"> {n}", "unit": "cycles", "command": cmd,
                "cause": "" if c_vel is not None and abs(c_vel - 25) <= 0.15 * 25 else
                "the drift rate is set by the integrator's local error (ode15s settings not given; ours "
                "rtol 1e-5)", "rtol": None})
    for preset in ("solid", "ga10-41"):
        tr = simulate(layout_preset(preset), cycles=None)
        out.append({"table": "§3.4.2", "quantity": f"{preset}: cycles to ε_ss < 0.5 mm (eq. 3.31)", "seed": 5,
                    "ours": int(tr.cycles_run), "unit": "cycles", "command": f"workbench dsnm --preset {preset} --json",
                    "cause": "" if abs(tr.cycles_run - 5) <= 0.75 else
                    "the rule checks at 5 then every 2 cycles (eq. 3.31), so 7 is the next possible answer "
                    "after 5; 'around 5' is not more precise", "rtol": None, "atol": 2.0})
    return out


if __name__ == "__main__":
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from examples._rows import print_rows
    print_rows(rows())
