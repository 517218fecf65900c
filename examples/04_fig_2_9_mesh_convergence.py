"""Fig. 2.9: mesh convergence of the CCM FE — "above 20,000 degrees of freedom, the changes
in rotation and stress were relatively small" (§2.3.4).

BTSCM456A upstroke (App. A.2 load) on the levels of benchmarks/mesh_convergence.py. Rows:
the DOF of the first level whose upstroke φtip is within 1 % of the next finer level's
(seed: 20 000), and the φtip change across that step (seed: "relatively small"; we hold
it to 1 %). quick: the three coarsest levels (5/4/3 mm), full: up to the default sizing
and 2.0/1.2/1.0 mm. Held out.
"""
TITLE = "Fig. 2.9 — mesh convergence (BTSCM456A upstroke)"

LEVELS_QUICK = ((5.0, 2.5, 2.5), (4.0, 2.0, 2.0), (3.0, 1.5, 1.5))
LEVELS_FULL = LEVELS_QUICK + (None, (2.0, 1.2, 1.0))


def levels(quick: bool = False) -> list[tuple[int, float, float]]:
    """(DOF, upstroke φtip rad, peak von Mises Pa) per level, coarse to fine."""
    from geometry.ccm import design_preset, plain
    from geometry.mesh import mesh_ccm
    from solvers.fe.results import standard_cases
    from solvers.fe.solver import FESolver
    d = plain(design_preset("btscm456a"))
    out = []
    for lev in (LEVELS_QUICK if quick else LEVELS_FULL):
        kw = {} if lev is None else dict(zip(("size_m", "hinge_size_m", "gap_size_m"), (v * 1e-3 for v in lev)))
        r = FESolver(mesh_ccm(d, **kw)).run(standard_cases(n_steps=3 if quick else 6, which="upstroke"))
        c = r.cases["upstroke"]
        out.append((r.dofs, float(c.tip_rad[0]), float(c.peak_von_mises_pa)))
    return out


def rows(quick: bool = False) -> list[dict]:
    from examples._ccm import row
    lv = levels(quick)
    cmd = "python benchmarks/mesh_convergence.py --preset btscm456a"
    first, change = None, None
    for (n0, p0, _), (n1, p1, _) in zip(lv[:-1], lv[1:]):
        if abs(p0 / p1 - 1) < 0.01:
            first, change = n0, abs(p0 / p1 - 1)
            break
    last = abs(lv[-2][1] / lv[-1][1] - 1)
    out = [row("Fig. 2.9", "φtip change between the two finest levels run (%)", 1.0, 100 * last, "%", cmd,
               atol=None if quick else 1.0,
               cause="" if last < 0.0115 else "the quick levels are all below the converged range (< 20 000 DOF)")]
    if first is not None:
        out.append(row("Fig. 2.9", "DOF of the first level within 1 % of the next [held out]", 20000, first, "DOF",
                       cmd, cause="" if abs(first / 20000 - 1) <= 0.15 else
                       "our quadratic tets converge at a different DOF count than COMSOL's mesh"))
    return out


if __name__ == "__main__":
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from examples._ccm import print_rows
    print_rows(rows())
