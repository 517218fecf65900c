"""Wing layout (issue 2 item 4): SPEC §2 lengths, placements, overlap (eq. 4.2), JSON round trip."""
import json
import math

import numpy as np
import pytest

from geometry.joint import cj_preset
from geometry.wing import (LAYOUT_PRESETS, CJPlacement, Spar, WingLayout, layout_from_rig, layout_preset,
                           les_frac_from_half_span_pct)


def test_spec2_lengths_to_0p1_mm():
    w = layout_preset("solid")
    mm = 1e3
    assert abs(w.les.length_m * mm - 503) < 0.1
    assert abs(w.ds.length_m * mm - 510) < 0.1
    assert abs(w.les_reach_m * mm - 512) < 0.1                       # wing root -> LES tip (Table 6.1)
    assert np.allclose(np.array(w.wing_root_m) * mm, [102, 9.4, -30], atol=0.1)
    assert np.allclose((w.ds_root - w.wing_root) * mm, [-168, -4, -30], atol=0.1)
    assert abs(np.linalg.norm(w.interface_point - w.wing_root) * mm - 433) < 0.1
    assert abs(w.les.diameter_m * mm - 3.96) < 1e-9 and abs(w.ds.diameter_m * mm - 1.80) < 1e-9
    # the interface point lies on the DS axis
    d = w.interface_point - w.ds_root
    assert np.allclose(np.cross(d, w.ds_direction), 0, atol=1e-12)
    # benchtop: 0.5 m root to tip, 4 mm spar, no DS
    b = layout_preset("csa-40")
    assert abs(b.les_reach_m - 0.5) < 1e-4 and b.ds is None and b.kind == "benchtop"


def test_modulus_is_physical():
    """SPEC §2: 134 GPa, not the printed 1.34 GPa. Static tip sag of the LES cantilever under its
    own weight, w = q L^4 / (8 EI), must be about a millimetre (a 1.34 GPa spar would sag ~0.1 m)."""
    s = layout_preset("solid").les
    q = s.mass_per_length_kg_m * 9.81
    sag = q * s.length_m ** 4 / (8 * s.ei_nm2)
    assert 0.5e-3 < sag < 5e-3
    soft = Spar(s.length_m, s.diameter_m, modulus_pa=1.34e9)
    assert q * s.length_m ** 4 / (8 * soft.ei_nm2) > 0.09


def test_overlapping_cjs_rejected():
    cj = cj_preset("ga20-15-l1")         # 50.8 mm long
    ok = [CJPlacement("les", 0.40, cj), CJPlacement("les", 0.40 + 0.0509 / 0.512, cj)]
    WingLayout(placements=tuple(ok))
    bad = [CJPlacement("les", 0.40, cj), CJPlacement("les", 0.40 + 0.0500 / 0.512, cj)]
    with pytest.raises(ValueError, match="overlap"):
        WingLayout(placements=tuple(bad))


def test_off_spar_rejected_with_reason():
    cj = cj_preset("ga10-41")            # 114 mm
    with pytest.raises(ValueError, match="off the spar"):
        WingLayout(placements=(CJPlacement("les", 0.98, cj),))
    with pytest.raises(ValueError, match="off the spar"):
        WingLayout(placements=(CJPlacement("les", 0.05, cj),))
    with pytest.raises(ValueError, match="center_frac"):
        CJPlacement("les", 1.5, cj)
    with pytest.raises(ValueError, match="center_frac"):
        CJPlacement("les", math.nan, cj)
    with pytest.raises(ValueError, match="spar"):
        CJPlacement("wing", 0.4, cj)
    with pytest.raises(ValueError, match="diagonal spar"):
        WingLayout(kind="benchtop", ds=None, placements=(CJPlacement("ds", 0.4, cj),))


def test_presets_round_trip_json():
    for name in LAYOUT_PRESETS:
        w = layout_preset(name)
        d = json.loads(json.dumps(w.to_dict()))
        w2 = WingLayout.from_dict(d)
        assert w2.to_dict() == w.to_dict()
    with pytest.raises(ValueError, match="unknown"):
        WingLayout.from_dict({**layout_preset("solid").to_dict(), "bogus": 1})
    with pytest.raises(ValueError, match="unknown"):
        layout_preset("nope")


def test_ga10_41_location_and_benchtop_markers():
    w = layout_preset("ga10-41")
    (a, c, b, p), = w.cj_intervals("les")
    # lL = 42 % of R = 518 mm from the body CM
    assert abs(c + (0.518 - 0.512) - 0.42 * 0.518) < 1e-9
    assert abs((b - a) - 0.114) < 1e-12
    assert abs(les_frac_from_half_span_pct(100.0) - 1.0) < 1e-12
    solid = layout_preset("benchtop-solid")
    spar_markers = [m for m in solid.markers if m[0] != "WR"]
    assert len(spar_markers) == 23 and spar_markers[-1] == ("S500", 0.5)
    assert np.allclose(np.diff([s for _, s in spar_markers]), 0.020)
    csa = layout_preset("csa-40")
    (a, c, b, p), = csa.cj_intervals("les")
    for _, s in csa.markers:
        assert not (a - 1e-9 < s < b + 1e-9)


def test_layout_from_rig():
    rig = {"schema": "rig/1", "kind": "benchtop",
           "spar": {"length_m": 0.5, "diameter_m": 0.004, "modulus_pa": 134e9, "density_kg_m3": 1600},
           "ccm": {"center_frac": 0.4, "length_m": 0.1143, "mass_kg": 0.0142,
                   "cj": {"ks_nm_per_rad": 1.7, "ka_rel": 3.88, "phi_sc_deg": -14, "beta": 0.0014}},
           "markers": {"WR": 0.0, "S440": 0.44}, "gravity": [0, 0, 9.81], "sample_rate_hz": 400}
    w = layout_from_rig(rig)
    assert w.kind == "benchtop" and len(w.placements) == 1
    assert abs(w.placements[0].cj.phi_sc_rad - math.radians(-14)) < 1e-12
    assert dict(w.markers)["S440"] == 0.44
    with pytest.raises(ValueError, match="schema"):
        layout_from_rig({**rig, "schema": "rig/2"})
    with pytest.raises(ValueError, match="station"):
        layout_from_rig({**rig, "markers": {"S900": 0.9}})
