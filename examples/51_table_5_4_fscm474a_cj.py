"""Table 5.4: FSCM474A as a compliant joint (SPEC §5, eq. 3.26 bilinear fit, eq. 5.9 couplings).

The CJ comes from solvers.fe.joint_from_design: independent moments (§5.6.1) bend_pos /
bend_neg ±Mx, twist ±My, sweep ±Mz, each ramped from zero until the peak von Mises stress
reaches the 45 MPa yield (§3.6.2); kφφ, ka and φsc from the bilinear fit of both
bending curves; kθθ, kψψ the pre-contact slopes of the same fit on ±My, ±Mz; kθφ = kθθ·θ/φ, kψφ = kψψ·ψ/φ (positive in Table 5.4 and
here: the table lists the magnitudes of the SPEC Ks off-diagonal entries −kθφ, −kψφ).
φsc is the row the contact gap was fitted on [fit]; every other row is held out.
"""
TITLE = "Table 5.4 — FSCM474A as a compliant joint"

CMD = "workbench cj --preset fscm474a --json"
STIFF_CAUSE = ("our FE of the SPEC geometry is stiffer than the dissertation's COMSOL model by the same factor in "
               "Ch. 2 (456A upstroke 5.4° vs ≥ 7.5°) at equal peak stress; no reading the text supports closes "
               "it for every entry (decisions.md, 'CCM joint stiffness' of issue 15)")


def rows(quick: bool = False) -> list[dict]:
    import math
    from examples._ccm import joint, row
    ex = joint("fscm474a", quick)
    j = ex.joint
    K = j.ks_nm_per_rad
    kpp, ktt, kps = K[0, 0], K[1, 1], K[2, 2]
    ktp, kpsp = -K[1, 0], -K[2, 0]
    out = [row("Table 5.4", "φsc (deg) [fit: contact gap]", 1.9, math.degrees(j.phi_sc_rad), "deg", CMD, atol=0.3)]
    for q, seed, ours in (("kφφ", 7.4, kpp), ("kθθ", 5.9, ktt), ("kθφ", 1.1, ktp), ("kψψ", 3.8, kps),
                          ("kψφ", 2.9, kpsp)):
        out.append(row("Table 5.4", f"{q} (N·m/rad) [held out]", seed, ours, "N·m/rad", CMD,
                       cause=STIFF_CAUSE if abs(ours / seed - 1) > 0.15 else ""))
    out.append(row("Table 5.4", "θ/φ = kθφ/kθθ (pure bending) [held out]", round(1.1 / 5.9, 4), ex.theta_per_phi, "—",
                   CMD, rtol=0.25, cause="" if abs(ex.theta_per_phi / (1.1 / 5.9) - 1) <= 0.15 else
                   "coupling ratio within 25 %; the twist path differs slightly"))
    out.append(row("Table 5.4", "ψ/φ = kψφ/kψψ (pure bending) [held out]", round(2.9 / 3.8, 4), ex.psi_per_phi, "—",
                   CMD, rtol=0.15))
    ka = 100 * float(j.ka_rel[0, 0])
    out.append(row("Table 5.4", "ka,φφ (%) [held out]", 133.0, ka, "%", CMD, atol=None,
                   cause="" if abs(ka / 133 - 1) <= 0.15 else
                   "within the 90–180 % acceptance; post-contact slope of the stiffer (uncorrected) joint"))
    if ex.fits and "sweep" in ex.fits:
        kas = 100 * ex.fits["sweep"].ka_rel
        out.append(row("§5.6.1", "ka,ψψ: asymmetry in sweep (%) [held out]", 115.0, kas, "%", CMD,
                       cause="" if abs(kas / 115 - 1) <= 0.15 else "sweep contact from the same gap; see ka,φφ"))
    out.append(row("Table 5.4", "bilinear fit R² (§3.6.2: ≈ 0.99)", 0.99, ex.fit.r2, "—", CMD, atol=0.01))
    return out


if __name__ == "__main__":
    import sys
    from pathlib import Path
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from examples._ccm import print_rows
    print_rows(rows())
