"""The wing as a wing (issue 18), without a browser: what the wing view sends to the scene is the
layout's geometry — spar tubes of the spars' real diameters, the membrane bounded by the LES and
DS up to their interface, the left wing the mirror image of the right — and a CJ is drawn as
its CCM solid exactly when the session knows the design it came from."""
from __future__ import annotations

import numpy as np
import pytest

from _apputil import copy_examples, open_app
from workbench import bridge

pytestmark = pytest.mark.skipif(bridge.wing_module() is None, reason="needs geometry.wing")


@pytest.fixture
def app(tmp_path):
    a = open_app(copy_examples(tmp_path / "sessions") / "ga10-41-wing.json")
    yield a
    a.stop()


def test_rest_wing_tubes_membrane_and_mirror_follow_the_layout(app):
    wv = app.views["wing"]
    lay = app.wing.layout
    assert lay.kind == "full" and not wv.running
    L = len(wv.anim.link_spar)
    assert len(wv.tube_instances) == 2 * L                              # one instance per link and wing
    from workbench.views.meshes import instance_rgb_shown
    shown = instance_rgb_shown(np.asarray(wv.tubes.batched_colors))     # each instance shows its link's colour
    for (side, k), j in wv.tube_instances.items():                      # (viser reads these as linear RGB)
        assert np.abs(shown[j] - np.asarray(wv.anim.link_colors[k], float)).max() <= 3.0
    # every link of both wings is drawn: its tube in the link frame is radius = diameter / 2 of its
    # spar, length = the spar's reach (along frame y); the drawn vertices are that tube in the pose
    # of the frame shown, and the left wing's are the mirror image of the right's
    from workbench.views.wing import _rot
    i = wv.frame
    for k, sp in enumerate(wv.anim.link_spar):
        spar = lay.les if sp == "les" else lay.ds
        v = np.asarray(wv.tube_local[k])
        assert np.hypot(v[:, 0], v[:, 2]).max() == pytest.approx(spar.diameter_m / 2, rel=1e-6)
        assert np.ptp(v[:, 1]) == pytest.approx(lay.reach_m(sp))
        drawn = wv.drawn_tube("r", k)
        pose = _rot(wv.anim.wxyz[i, k]) @ v.T
        assert np.allclose(drawn, pose.T + wv.anim.pos_m[i, k], atol=1e-6)
        left, mirrored = wv.drawn_tube("l", k), drawn * (1, -1, 1)
        gap = np.linalg.norm(left[:, None] - mirrored[None], axis=-1)
        assert gap.min(axis=0).max() < 1e-6 and gap.min(axis=1).max() < 1e-6
    assert np.allclose(wv.anim.pos_m[i, 0], lay.wing_root) and np.allclose(wv.anim.pos_m[i, 1], lay.ds_root,
                                                                           atol=1e-6)
    # membrane: LES from the wing root to the interface, DS from its root to the interface, then mirrored
    v = np.asarray(wv._membrane.vertices)
    n = bridge.MEMBRANE_POINTS
    assert np.allclose(v[0], lay.wing_root) and np.allclose(v[n - 1], lay.interface_point)
    assert np.allclose(v[n], lay.ds_root) and np.allclose(v[2 * n - 1], lay.interface_point, atol=1e-9)
    assert np.allclose(v[2 * n:], v[:2 * n] * (1, -1, 1))
    assert wv.cj_kinds == ["joint"]                        # GA10-41's CJ: no design known → a labelled joint


@pytest.mark.skipif(bridge.ccm_module() is None, reason="needs geometry.ccm")
def test_cj_from_a_design_is_drawn_as_that_designs_solid_on_its_spar(app):
    wv = app.views["wing"]
    s = app.session
    cj = s.wing["placements"][0]["cj"]
    # what "make compliant joint" records: the design the CJ was computed from
    app.context("test").change(ui={**s.ui, "cj_designs": {bridge.cj_digest(cj): s.design}})
    assert wv.cj_kinds == ["ccm"]
    solid = bridge.ccm_module().build_solid(bridge.ccm_module().CCMDesign.from_dict(s.design))
    h = wv._cj_solid_handles[0]
    v = np.asarray(h.vertices)
    assert len(v) == len(solid.vertices_m)
    assert np.ptp(v[:, 1]) == pytest.approx(solid.length_m, rel=1e-3)        # along the spar (frame y)
    assert abs(v[:, 1].min() + v[:, 1].max()) < 1e-9                          # centred on the CJ centre
    fr = wv._cj_frames[0]
    p = app.wing.layout.placements[0]
    assert np.allclose(fr.position, app.wing.layout.les_point(p.center_frac * app.wing.layout.les_reach_m))
    assert np.allclose(wv._cj_frames[1].position, np.asarray(fr.position) * (1, -1, 1))   # the left wing's
    # a CJ named after a reference design is that design's too
    pl = app.wing.layout.placements[0]
    from geometry.joint import CJ_PRESETS
    app.context("test").change(wing=bridge.wing_with_cj(s.wing, 0, CJ_PRESETS["fscm474a"].to_dict()))
    assert wv.cj_kinds == ["ccm"] and pl.spar == app.wing.layout.placements[0].spar


def test_camera_presets_frame_the_wing(app):
    wv = app.views["wing"]
    for name in ("front", "top", "side"):
        pos, look = wv.camera(name)
        d = np.asarray(pos) - np.asarray(look)
        assert np.linalg.norm(d) > app.wing.layout.half_span_m         # far enough to see a half span
    assert np.argmax(np.abs(np.subtract(*wv.camera("front")))) == 0       # front: from +x
    assert np.argmax(np.abs(np.subtract(*wv.camera("top")))) == 2         # top: along z
    assert np.argmax(np.abs(np.subtract(*wv.camera("side")))) == 1        # side: from +y
    with pytest.raises(ValueError, match="camera preset"):
        wv.camera("under")


def test_stroke_envelope_frames_span_one_stroke_evenly():
    """The envelope's frames on a tip height that is not a pure sinusoid (second harmonic, cycle not
    starting at the top): top and bottom of the stroke included, heights evenly spaced to within one
    frame's travel, all of one stroke (no frame of the other)."""
    from workbench.views.wing import envelope_frames
    t = np.linspace(0, 1, 201)[:-1]
    z = 0.3 * np.sin(2 * np.pi * t + 1.0) + 0.05 * np.sin(4 * np.pi * t)
    k = envelope_frames(z, 7)
    assert len(k) == 7
    assert z[k[0]] == z.max() or z[k].max() == z.max()
    assert z[k].min() == z.min()
    zs = np.sort(z[k])[::-1]
    step = (z.max() - z.min()) / 6
    travel = np.abs(np.diff(z)).max()
    assert np.all(np.abs(np.diff(zs) + step) <= travel + 1e-12)
    top, bot = int(np.argmax(z)), int(np.argmin(z))
    span = (np.arange(len(z)) - top) % len(z)
    assert np.all(span[k] <= (bot - top) % len(z))          # every frame between the top and the bottom
