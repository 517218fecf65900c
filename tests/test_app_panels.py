"""App panels without a browser: the designer explains invalid designs in words and keeps the
last valid one, its solid tracks the geometry and exports a closed mesh of the same volume,
the wing panel refuses bad placements with a reason, and `workbench serve` refuses bad flags."""
from __future__ import annotations

import json
import subprocess
import sys
from types import SimpleNamespace

import pytest

from _apputil import ROOT, copy_examples, free_port, wait_until, open_app
from workbench import bridge

needs_ccm = pytest.mark.skipif(bridge.ccm_module() is None, reason="geometry.ccm not in this build")


@pytest.fixture
def app(tmp_path):
    folder = copy_examples(tmp_path / "sessions")
    a = open_app(folder / "fscm474a-design.json")
    yield a
    a.stop()


def _set(app, key, value):
    app.designer.sliders[key].value = value
    return app.designer.sliders[key]


@needs_ccm
def test_designer_shows_reference_design_and_tracks_geometry(app):
    d = app.designer
    wait_until(lambda: d.last_view is not None, "the first solid")
    v0 = d.last_view
    # FSCM474A: SPEC §3 says 45–52 mm long and 6–11 g (7.4 g as made)
    assert 45e-3 <= v0.length_m <= 52e-3 and 6e-3 <= v0.mass_kg <= 11e-3
    assert v0.watertight and v0.components == 1
    assert f"{v0.mass_kg * 1e3:.2f} g" in d.info.content
    _set(app, "rt_mm", 3.0)                        # thinner hinge ring → less Delrin
    wait_until(lambda: d.last_view.design.rt_m == pytest.approx(3.0e-3), "the thinner solid")
    assert d.last_view.mass_kg < v0.mass_kg
    assert app.session.design["rt_m"] == pytest.approx(3.0e-3)
    assert app.session.presets["design"] is None   # no longer the preset


@needs_ccm
def test_designer_explains_invalid_combination_and_keeps_last_valid(app):
    d = app.designer
    wait_until(lambda: d.last_view is not None, "the first solid")
    _set(app, "rt_mm", 4.0)
    wait_until(lambda: d.last_view.design.rt_m == pytest.approx(4.0e-3), "Rt 4")
    good = dict(app.session.design)
    _set(app, "rc_mm", 2.5)                         # Rc − Rt/2 = 0.5 mm < 1 mm (eq. 2.5/5.3)
    wait_until(lambda: d.last_error is not None, "the refusal")
    assert "inner radius" in d.last_error and "1 mm" in d.last_error
    assert "Invalid design" in d.info.content and d.mesh_handle is None
    assert app.session.design == good               # the session keeps the last valid design
    _set(app, "rc_mm", 3.5)
    wait_until(lambda: d.mesh_handle is not None and d.last_error is None, "a valid solid again")


@needs_ccm
@pytest.mark.parametrize("fmt", ["stl", "3mf", "glb"])
def test_export_is_the_same_closed_solid(app, fmt):
    import trimesh
    d = app.designer
    wait_until(lambda: d.last_view is not None, "the first solid")
    d.export_fmt.value = fmt
    d._on_export(SimpleNamespace(client=None))
    out = app.store.folder / "exports" / f"fscm474a-design-ccm.{fmt}"
    assert out.is_file()
    m = trimesh.load(out, force="mesh")
    scale = 1.0 if fmt == "glb" else 1e-3             # STL/3MF in mm, GLB in m
    assert m.is_watertight
    assert m.volume * scale ** 3 == pytest.approx(d.last_view.volume_m3, rel=1e-3)


def test_wing_refuses_bad_placements_with_reason(app):
    w = app.wing
    before = app.session.wing
    assert not w.move_cj(0, "les", 0.9999)          # the CJ would stick out past the LES tip
    assert "off the spar" in w.last_error or "within 1 mm" in w.last_error
    assert app.session.wing == before and "Refused" in w.reason.content
    assert w.move_cj(0, "ds", 0.5)                  # moving to the diagonal spar is fine
    assert app.session.wing["placements"][0]["spar"] == "ds"
    assert w.pos.value == pytest.approx(50.0)


@pytest.mark.parametrize("argv, word", [(["serve", "--port", "70000"], "--port"),
                                        (["serve", "no-such-session.json"], "does not exist")])
def test_serve_refuses_bad_arguments(argv, word, tmp_path):
    r = subprocess.run([sys.executable, "-m", "workbench", *argv, "--json"], cwd=ROOT, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 2
    assert word in json.loads(r.stdout)["error"]


def test_serve_prints_url_serves_locally_and_stops_cleanly(tmp_path):
    import signal
    import urllib.request
    folder = copy_examples(tmp_path / "sessions")
    port = free_port()
    p = subprocess.Popen([sys.executable, "-m", "workbench", "serve", str(folder / "ga10-41-wing.json"),
                          "--port", str(port), "--json"], cwd=ROOT, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    err_lines = []
    try:
        for line in p.stderr:                     # the app is ready once it prints its URL
            err_lines.append(line)
            if "serving at" in line:
                break
        assert p.poll() is None, "".join(err_lines)
        assert urllib.request.urlopen(f"http://127.0.0.1:{port}/", timeout=30).status == 200
    finally:
        p.send_signal(signal.SIGTERM)
        out, err = p.communicate(timeout=60)
    assert p.returncode == 0, err
    err = "".join(err_lines) + err
    assert f"serving at http://127.0.0.1:{port}" in err
    assert json.loads(out) == {"url": f"http://127.0.0.1:{port}", "stopped": True}   # one JSON object


@pytest.mark.skipif(bridge.dsnm_module() is None, reason="solvers.dsnm not in this build")
def test_animation_poses_keep_the_spar_joined_and_phases_in_order(tmp_path):
    """The playback data (link CM + Euler parameters → wxyz, rods in link frames) must draw a
    joined spar: each link's outboard end meets the next link's inboard end (the spherical
    joints of the model) in every frame, and the phase labels run A→B→C→D at the run's marks."""
    import numpy as np
    from geometry.wing import layout_preset
    from solvers.dsnm import simulate
    traj = simulate(layout_preset("csa-40"), cycles=1, spar_flex=False)
    path = tmp_path / "run.npz"
    traj.save_npz(path)
    anim = bridge.load_animation(path)

    def rot(q):
        w, x, y, z = q
        return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                         [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                         [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
    nl = anim.pos_m.shape[1]
    assert nl >= 2
    gap = 0.0
    tip_z = []
    for f in range(0, len(anim.t_s), 5):
        ends = [(anim.pos_m[f, k] + rot(anim.wxyz[f, k]) @ anim.link_segments_m[k, 0],
                 anim.pos_m[f, k] + rot(anim.wxyz[f, k]) @ anim.link_segments_m[k, 1]) for k in range(nl)]
        for k in range(nl - 1):
            gap = max(gap, np.linalg.norm(ends[k][1] - ends[k + 1][0]))
        tip_z.append(ends[-1][1][2])
    assert gap < 1e-4                 # joined within the constraint tolerance (m)
    assert np.ptp(tip_z) > 0.1        # and the tip really flaps (±28° over ~0.5 m: a few hundred mm)
    # the root end stays at the wing root (clamped rig)
    root = anim.pos_m[:, 0] + np.einsum("fij,j->fi", np.array([rot(q) for q in anim.wxyz[:, 0]]),
                                        anim.link_segments_m[0, 0])
    assert np.ptp(root, axis=0).max() < 1e-4
    marks = traj.phase_times_s[0]
    for label, tm in zip("ABCD", marks):
        i = int(np.searchsorted(anim.t_s, tm + 1e-9))
        if i < len(anim.t_s):
            assert anim.phase[i] == label
    assert list(dict.fromkeys(anim.phase)) == ["A", "B", "C", "D"]
    assert anim.loop_end - anim.loop_start == traj.samples_per_cycle
    assert len(anim.cj_marks) == 1   # the CSA joint


def test_session_panel_open_save_and_refusal(app):
    sp = app.session_panel
    sp.open("benchtop-csa40.json")
    assert app.store.current.name == "benchtop-csa40.json" and not app.dirty
    assert app.wing.layout.kind == "benchtop" and app.session.presets["wing"] == "csa-40"
    if bridge.ccm_module() is not None:
        assert app.designer.kind.value == "btscm"
        assert app.designer.sliders["theta_a_deg"].disabled
    before = app.session
    bad = app.store.folder / "broken.json"
    bad.write_text('{"schema": "session/1", "name": ')
    sp.open("broken.json")
    assert "Open refused" in sp.msg.content and "not valid JSON" in sp.msg.content
    assert app.session == before and app.store.current.name == "benchtop-csa40.json"
    sp.save_as("../escape.json")
    assert "outside" in sp.msg.content and not (app.store.folder.parent / "escape.json").exists()
    assert app.wing.move_cj(0, "les", 0.5)
    assert app.dirty
    sp.save()
    assert not app.dirty
    from workbench.session import load_session
    assert load_session(app.store.folder / "benchtop-csa40.json") == app.session


def test_session_tab_lists_only_session_files(tmp_path):
    folder = copy_examples(tmp_path)
    (folder / "notes.json").write_text('{"hello": 1}')
    app = open_app(folder / "ga10-41-wing.json")
    try:
        sp = app.session_panel
        opts = set(sp.files.options)
        assert "ga10-41-wing.json" in opts and "benchtop-csa40.json" in opts
        for n in ("zdt1.study.json", "btscm.study.json", "benchtop-rig.json", "notes.json"):
            assert n not in opts and f"`{n}`" in sp.others_md.content
        assert "study file" in sp.others_md.content and "rig description" in sp.others_md.content
        for n in opts:              # each offered file opens
            sp.open(n)
            assert sp.msg.content.startswith("Opened"), sp.msg.content
    finally:
        app.stop()


def test_no_panel_imports_or_reaches_another_panel():
    """Panels talk through the session: no panel module imports another panel module, none
    holds the app (only its PanelContext), and no hand-kept ``_applying`` counter is left."""
    import ast
    panels = sorted((ROOT / "workbench" / "panels").glob("*.py"))
    names = {p.stem for p in panels}
    for p in panels:
        tree = ast.parse(p.read_text())
        for n in ast.walk(tree):
            if isinstance(n, ast.ImportFrom):
                mod = (n.module or "")
                assert not (n.level == 1 and mod in names), f"{p.name} imports panel {mod}"
                assert "panels" not in mod.split("."), f"{p.name} imports {mod}"
            if isinstance(n, ast.Attribute):
                assert n.attr != "app", f"{p.name}:{n.lineno} reaches the app (.app)"
    for p in (ROOT / "workbench").rglob("*.py"):
        assert "_applying" not in p.read_text(), f"{p} still keeps an _applying counter"


def test_panels_follow_session_changes_made_elsewhere(app):
    """A change made through one panel's context reaches the others (and not the maker): the
    designer shows a design put into the session, the wing panel a wing, and the session's
    wing-with-a-new-CJ (what 'make compliant joint' does) keeps spar and position."""
    from geometry.joint import CJ_PRESETS
    from geometry.wing import layout_preset
    ctx = app.context("test")
    heard = []
    ctx.on_session(lambda s, changed: heard.append(changed))
    ctx.change(wing=layout_preset("csa-40").to_dict())
    assert app.wing.layout.kind == "benchtop" and app.wing.layout.to_dict() == app.session.wing
    assert heard == []                                     # the maker does not hear its own change
    app.context("other").change(dsnm={"cycles": 3})
    assert heard == [frozenset({"dsnm"})] and app.dsnm.cycles.value == 3
    cj = CJ_PRESETS["csa-40"] if "csa-40" in CJ_PRESETS else next(iter(CJ_PRESETS.values()))
    before = app.wing.layout.placements[0]
    ctx.change(wing=bridge.wing_with_cj(app.session.wing, 0, cj.to_dict()))
    p = app.wing.layout.placements[0]
    assert (p.spar, p.center_frac) == (before.spar, before.center_frac) and p.cj.to_dict() == cj.to_dict()
    assert app.wing.fields["k_phiphi"].value == pytest.approx(cj.k_phiphi, abs=1e-6)
    with pytest.raises(ValueError, match="selected CJ = 5"):
        bridge.wing_with_cj(app.session.wing, 4, cj.to_dict())
    if bridge.ccm_module() is not None:
        d = bridge.design_preset_dict("btscm456a")
        ctx.change(design=d)
        assert app.designer.kind.value == "btscm"
        wait_until(lambda: d == (app.designer.last_view.design.to_dict() if app.designer.last_view else None),
                   "the designer builds the design put into the session")
