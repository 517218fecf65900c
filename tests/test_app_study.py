"""Headless tests of the Study tab (issue 10): the numbers it shows are the archive's,
the front is the APOF, a selected CCM design becomes the Designer's solid, bad edits
are refused naming the field."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from _apputil import copy_examples, wait_until, open_app
from workbench import bridge

needs = pytest.mark.skipif(bridge.optimize_module() is None, reason="needs solvers.optimize")


def _run(folder, name, **budget):
    from solvers.optimize import run_study_file
    doc = json.loads((folder / "zdt1.study.json").read_text())
    doc.update(name=name, archive=f"{name}.archive.jsonl", budget={"population": 12, "generations": 4, **budget})
    (folder / f"{name}.study.json").write_text(json.dumps(doc))
    run_study_file(folder / f"{name}.study.json", workers=1)
    return folder / f"{name}.archive.jsonl"


def _app_with_finished_study(tmp_path, name, what, ready=lambda p: True, **budget):
    """A finished small ZDT1 study ``name`` (``budget``), the app opened beside it with the study
    loaded in the Study tab and its front shown (``ready(panel)`` also true); returns (app, panel)."""
    folder = copy_examples(tmp_path)
    _run(folder, name, **budget)
    app = open_app(folder / "benchtop-csa40.json")
    p = app.study
    p.load_file(f"{name}.study.json")
    wait_until(lambda: p.state is not None and p.front and ready(p), what)
    return app, p


@needs
def test_study_state_counts_and_hypervolume_match_the_archive(tmp_path):
    from pymoo.indicators.hv import HV
    from solvers.insight import nondominated_mask
    from solvers.optimize.archive import read_archive
    arch = _run(copy_examples(tmp_path), "z")
    recs = read_archive(arch).records
    st = bridge.read_study_state(arch, ref_point=(1.1, 10.0))
    assert st.generation == 4
    assert st.evaluations == sum(r["status"] in ("ok", "failed") for r in recs)
    assert st.cache_hits == sum(r["status"] == "duplicate" for r in recs)
    assert st.evaluations + st.cache_hits + st.infeasible == len(recs) == 12 * 5
    # hypervolume: an independent pymoo call on the non-dominated F of the records
    F = np.array([r["F"] for r in recs if r["status"] == "ok"])
    hv = HV(ref_point=np.array([1.1, 10.0]))(F[nondominated_mask(F)])
    assert st.hypervolume == pytest.approx(hv, rel=1e-12)
    # ZDT1: f2 ≥ 1 − √f1 everywhere (the analytic front bounds every design from below)
    assert np.all(F[:, 1] >= 1 - np.sqrt(F[:, 0]) - 1e-12)
    # a missing archive is an empty state, not an error
    assert bridge.read_study_state(tmp_path / "none.jsonl").generation == -1


@needs
def test_study_doc_edits_validated():
    doc = json.loads((bridge.Path(__file__).resolve().parents[1] / "sessions" / "zdt1.study.json").read_text())
    d = bridge.study_doc_with(doc, population=8, generations=2)
    assert d["budget"] == {"population": 8, "generations": 2} and doc["budget"]["population"] == 40
    with pytest.raises(ValueError, match="population"):
        bridge.study_doc_with(doc, population=2)
    with pytest.raises(ValueError, match="family"):
        bridge.study_doc_with(doc, family="no-such-family")
    with pytest.raises(ValueError):
        bridge.study_doc_with(doc, variables=[{"name": "x1", "lower": 1, "upper": 0}])


@needs
def test_ccm_record_becomes_that_design():
    d = bridge.ccm_design_of_record("btscm_standin", {"gap_mm": 0.75},
                                    {"phi_c_deg": 80.0, "phi_j_deg": 100.0, "rc_mm": 3.0, "rt_mm": 3.2})
    assert d["kind"] == "btscm"
    assert math.degrees(d["phi_c_rad"]) == pytest.approx(80.0)
    assert math.degrees(d["phi_j_rad"]) == pytest.approx(100.0)
    assert d["rc_m"] == pytest.approx(3.0e-3) and d["rt_m"] == pytest.approx(3.2e-3)
    assert d["gap_m"] == pytest.approx(0.75e-3)
    with pytest.raises(ValueError):
        bridge.ccm_design_of_record("btscm_standin", {}, {"phi_c_deg": 500.0})


@needs
@pytest.mark.skipif(bridge.ccm_module() is None, reason="needs geometry.ccm")
def test_panel_front_is_apof_filters_count_and_selection_loads_solid(tmp_path):
    from solvers.insight import nondominated_mask
    folder = copy_examples(tmp_path)
    from solvers.optimize import run_study_file
    doc = json.loads((folder / "btscm.study.json").read_text())
    doc.update(budget={"population": 12, "generations": 2}, archive="b.archive.jsonl")
    (folder / "b.study.json").write_text(json.dumps(doc))
    run_study_file(folder / "b.study.json", workers=1)
    app = open_app(folder / "benchtop-csa40.json")
    try:
        p = app.study
        p.load_file("b.study.json")
        wait_until(lambda: p.state is not None and p.front, "the front")
        recs = [r for r in p.state.records if r["status"] == "ok" and (r["penalty"] or 0) <= 0]
        F = np.array([r["F"] for r in recs])
        nd = {recs[i]["id"] for i in np.flatnonzero(nondominated_mask(F))}
        assert {r["id"] for r in p.front} <= {r["id"] for r in p.state.records}
        # every front design is non-dominated among the unpenalised ones (the APOF rule)
        assert {r["id"] for r in p.front} <= nd | {r["id"] for r in p.state.records if r["status"] == "duplicate"}
        assert len(p._nodes) == len(p.front)
        # a filter on one objective keeps exactly the designs within it, and the funnel counts them
        name = p._objective_names()[-1]
        vals = sorted(r["outputs"][name] for r in p.front)
        cut = vals[len(vals) // 2]
        p._filter_boxes[name][1].value = f"{cut!r}"
        wait_until(lambda: all(r["outputs"][name] <= cut for r in p.front), "the filter applied")
        assert len(p.front) == sum(v <= cut for v in vals)
        assert f"| {len(p.front)} |" in p.funnel_md.content
        with pytest.raises(ValueError, match="not a number"):
            p._filter_boxes[name][0].value = "abc"
            p.filter_steps()
        p._filter_boxes[name][0].value = ""
        # selecting a point: its inputs are shown and its solid is the Designer's
        rec = p.front[0]
        v0 = app.designer.last_view
        p.select(int(rec["id"]))
        assert f"Design {rec['id']}" in p.selected_md.content
        assert math.degrees(app.session.design["phi_c_rad"]) == pytest.approx(rec["inputs"]["phi_c_deg"])
        wait_until(lambda: app.designer.last_view is not v0 and app.designer.last_view is not None
                   and abs(math.degrees(app.designer.last_view.design.phi_c_rad) - rec["inputs"]["phi_c_deg"])
                   < 1e-9, "its solid built")
        # running again over an existing archive is refused (Resume continues it instead)
        with pytest.raises(ValueError, match="Resume"):
            p.run(resume=False)
    finally:
        app.stop()


@needs
def test_insight_forest_and_sensitivity_on_zdt1(tmp_path):
    """ZDT1: f1 = x1, so x1 carries f1's importance; backward differences of f1, f2 match
    the analytic derivatives (f1 linear: exact; f2 = g − √(x1·g), g = 1 + 3(x2+x3+x4))."""
    app, p = _app_with_finished_study(tmp_path, "zi", "the front", population=20, generations=3)
    try:
        ins = app.insight
        ins.trees.value = 30
        job = ins.run_forests()
        job.wait(300)
        wait_until(lambda: ins.forest_result is not None, "forest result shown")
        imp = ins.forest_result["importance"]["f1"]
        assert max(imp, key=imp.get) == "x1" and imp["x1"] > 0.8
        assert sum(imp.values()) == pytest.approx(1.0)
        assert "| x1 |" in ins.forest_md.content
        rec = p.front[len(p.front) // 2]
        p.select(int(rec["id"]))
        ins.delta.value = 0.01
        ins.run_sensitivity().wait(300)
        wait_until(lambda: ins.sens_result is not None, "sensitivity shown")
        s = ins.sens_result
        x = rec["inputs"]
        g = 1 + 3 * (x["x2"] + x["x3"] + x["x4"])
        assert s["x1"]["f1"] == pytest.approx(1.0, rel=1e-9)      # also when x1 sits on its bound 0
        assert s["x2"]["f1"] == pytest.approx(0.0, abs=1e-12)
        # ∂f2/∂x2 = 3(1 − ½√(x1/g)); a 1 % step: error O(step) of a smooth term
        assert s["x2"]["f2"] == pytest.approx(3 * (1 - 0.5 * math.sqrt(x["x1"] / g)), rel=1e-2)
        ins.matrix()
        assert ins._matrix is not None
    finally:
        app.stop()


def test_sensitivity_steps_stay_in_bounds():
    b = {"a": (0.0, 1.0), "b": (2.0, 10.0)}
    st = bridge.sensitivity_steps({"a": 0.0, "b": 5.0}, b, 0.05)
    assert st["a"] == pytest.approx(-0.05)          # on the lower bound: forward, 5 % of the range
    assert st["b"] == pytest.approx(0.25)           # inside: δ·x backward
    st = bridge.sensitivity_steps({"a": 1.0, "b": 2.05}, b, 0.05)
    assert st["a"] == pytest.approx(0.05)           # δ·x backward stays in bounds
    assert st["b"] == pytest.approx(-0.4)           # 2.05 − 0.1025 < 2: range step, forward


@needs
def test_study_built_in_the_gui_is_saved_validated_and_confined(tmp_path):
    from solvers.optimize import load_study
    folder = copy_examples(tmp_path)
    app = open_app(folder / "benchtop-csa40.json")
    try:
        p = app.study
        p.load_file("zdt1.study.json")
        p.population.value = 10
        p._var_rows["x3"][0].value = p._var_rows["x4"][0].value = False      # drop x3, x4
        p._var_rows["x2"][2].value = "0.5"
        path = p.save_as("mine.study.json")
        spec, arch = load_study(path)
        assert arch.name == "mine.archive.jsonl"          # its own archive, not zdt1's
        assert spec.population == 10 and [(v.name, v.upper) for v in spec.variables] == [("x1", 1), ("x2", 0.5)]
        assert arch.parent == folder.resolve() or arch.parent == folder
        assert "mine.study.json" in p.file.options
        p._var_rows["x2"][1].value = "2"                 # lower > upper
        with pytest.raises(ValueError, match="x2"):
            p.save_as("bad.study.json")
        assert not (folder / "bad.study.json").exists()
        p._var_rows["x2"][1].value = "abc"
        with pytest.raises(ValueError, match="x2: lower"):
            p.save_as("bad.study.json")
        p._var_rows["x2"][1].value = "0"
        p.family_params.value = "[1"
        with pytest.raises(ValueError, match="JSON"):
            p.save_as("bad.study.json")
        p.family_params.value = "{}"
        with pytest.raises(ValueError):
            p.save_as("../escape.study.json")
        assert not (folder.parent / "escape.study.json").exists()
        with pytest.raises(ValueError, match="study.json"):
            p.save_as("mine.json")
        with pytest.raises(ValueError, match="already"):
            p.add_variable("x1")
        p.add_variable("x7")
        assert p.built_doc()["variables"][-1] == {"name": "x7", "lower": 0.0, "upper": 1.0}
    finally:
        app.stop()


def _fill_from(p, doc):
    """Type ``doc`` into the Study tab's builder control by control (as a user would)."""
    p.family.value = doc["family"]
    p.study_name.value = doc["name"]
    p.family_params.value = json.dumps(doc.get("family_params", {}))
    want = {v["name"]: v for v in doc["variables"]}
    for n, (use, lo, hi) in p._var_rows.items():
        use.value = n in want
        if n in want:
            lo.value, hi.value = repr(want[n]["lower"]), repr(want[n]["upper"])
    objs = {o["output"]: o for o in doc["objectives"]}
    pens = {q["output"]: q for q in doc.get("penalties", [])}
    for o, (role, sense, sc, cut, w) in p._out_rows.items():
        role.value = "objective" if o in objs else "penalty" if o in pens else "off"
        row = objs.get(o) or pens.get(o)
        if row:
            sense.value = "maximise" if row.get("duality", 1) == -1 else "minimise"
            sc.value = repr(row.get("scaling", 1))
            cut.value = "" if row.get("cutoff") is None else repr(row["cutoff"])
            w.value = repr(row.get("weight", 0))
    p.linear.value = "\n".join(" + ".join(f"{c}*{k}" for k, c in lc["coefficients"].items()) + f" <= {lc['upper']}"
                               for lc in doc.get("constraints", {}).get("linear", []))
    for c, h in p._nonlin_rows.items():
        h.value = c in doc.get("constraints", {}).get("nonlinear", [])
    p.population.value = doc["budget"]["population"]
    p.generations.value = doc["budget"]["generations"]
    p.seed.value = doc["seed"]
    p.stall.value = doc["convergence"]["stall_generations"]
    p.spread_tol.value = repr(doc["convergence"]["spread_tolerance"])


@needs
@pytest.mark.parametrize("example", ["btscm.study.json", "dsnm-config1.study.json"])
def test_gui_built_study_equals_the_same_study_loaded_from_file(tmp_path, example):
    """A study typed into the builder's controls (no study file in the folder to start from)
    validates through solvers.optimize's study-file schema and parses to the same StudySpec as
    the example file; loading the file fills the controls so that building again gives it back."""
    import shutil
    from solvers.optimize import load_study, parse_study
    from _apputil import ROOT
    folder = tmp_path / "s"
    folder.mkdir()
    shutil.copy(ROOT / "sessions" / "benchtop-csa40.json", folder)
    doc = json.loads((ROOT / "sessions" / example).read_text())
    app = open_app(folder / "benchtop-csa40.json")
    try:
        p = app.study
        assert p.file.options == ("(none)",)
        _fill_from(p, doc)
        if example.startswith("dsnm"):          # dsnm_cj takes any variable names: add them by name
            for v in doc["variables"]:
                p.add_variable(v["name"])
            _fill_from(p, doc)
        path = p.save_as(example)
        file_spec, _ = load_study(ROOT / "sessions" / example)
        gui_spec = parse_study(json.loads(path.read_text()))
        assert gui_spec == file_spec
        assert gui_spec.linear == file_spec.linear and gui_spec.objectives == file_spec.objectives
        # and a penalty typed in the GUI lands in the spec's penalties
        out = next(o for o, r in p._out_rows.items() if r[0].value == "off")
        p._out_rows[out][0].value = "penalty"
        with pytest.raises(ValueError, match="cutoff"):
            p.built_doc()
        p._out_rows[out][3].value = "2.5"
        assert parse_study(p.built_doc()).penalties[-1].output == out
        # the other way: the file loaded fills the controls, and building again gives the same study
        shutil.copy(ROOT / "sessions" / example, folder / ("f-" + example))
        p.load_file("f-" + example)
        assert parse_study(p.built_doc()) == file_spec
    finally:
        app.stop()


@needs
def test_front_colour_legend_is_the_colour_by_objectives_range(tmp_path):
    """The scene's colour bar of the APOF spheres: its objective and range are the colour-by
    objective's over the shown front, and its ends are the colours of the extreme spheres."""
    from workbench.panels.study import LEGEND_STEPS
    app, p = _app_with_finished_study(tmp_path, "zl", "the front and legend",
                                      lambda p: len(p.front) > 2 and p.legend is not None, population=16, generations=3)
    try:
        for name in ("f2", "f1"):
            p.color_by.value = name
            wait_until(lambda: p.legend is not None and p.legend["objective"] == name, f"legend for {name}")
            vals = {int(r["id"]): float(r["outputs"][name]) for r in p.front}
            lg = p.legend
            assert (lg["low"], lg["high"]) == (min(vals.values()), max(vals.values()))
            assert lg["high"] > lg["low"]
            assert len(lg["colors"]) == LEGEND_STEPS == sum(1 for h in p._legend_nodes if "/b" in h.name)
            # the extreme spheres wear the bar's end colours (viridis of 0 and 1)
            hi_id, lo_id = max(vals, key=vals.get), min(vals, key=vals.get)
            if p.selected_id not in (hi_id, lo_id):
                assert tuple(p._nodes[hi_id].color) == lg["top_color"]
                assert tuple(p._nodes[lo_id].color) == lg["bottom_color"]
            texts = {h.name.rsplit("/", 1)[-1]: h.text for h in p._legend_nodes if "/b" not in h.name}
            assert texts["name"] == f"colour: {name}"
            assert texts["high"] == f"{lg['high']:.4g}" and texts["low"] == f"{lg['low']:.4g}"
        # a filter narrows the front, and the legend's range follows it
        p._filter_boxes["f1"][1].value = repr(sorted(r["outputs"]["f1"] for r in p.front)[len(p.front) // 2])
        wait_until(lambda: p.legend is not None and p.legend["high"] == max(r["outputs"]["f1"] for r in p.front),
                   "the legend after filtering")
    finally:
        app.stop()


@needs
def test_dashboard_history_table_and_parallel_coordinates_share_the_selection(tmp_path):
    """Study dashboard (issue 18) on a finished ZDT1 study: the hypervolume per generation is
    pymoo's HV of the non-dominated designs up to that generation (never decreasing), the best
    objective is the minimum so far; the trial table lists the spheres' designs sorted; picking a
    trial in Insight's parallel coordinates selects the same design in the Study tab (sphere,
    table mark, Design dropdown), and the parallel coordinates draw every evaluated design."""
    from pymoo.indicators.hv import HV
    from solvers.insight import nondominated_mask
    from solvers.optimize import run_study_file
    from _study_util import write_study, zdt1_doc
    folder = copy_examples(tmp_path)
    write_study(folder, zdt1_doc(pop=10, gens=3))
    run_study_file(folder / "z.study.json", workers=1)
    app = open_app(folder / "benchtop-csa40.json")
    try:
        p, ins = app.study, app.insight
        p.load_file("z.study.json")
        wait_until(lambda: p.history is not None and p.front, "the history and the front")
        st = p.state
        ok = [r for r in st.records if r["status"] == "ok" and (r.get("penalty") or 0) <= 0]
        h = p.history
        assert h["generation"] == sorted({int(r["gen"]) for r in st.records})
        for g, hv, best in zip(h["generation"], h["hypervolume"], h["best"]):
            F = np.array([r["F"] for r in ok if int(r["gen"]) <= g])
            P = F[nondominated_mask(F)]
            P = P[np.all(P < np.asarray(st.ref_point), axis=1)]
            assert hv == pytest.approx(float(HV(ref_point=np.asarray(st.ref_point))(P)) if len(P) else 0.0)
            assert best == pytest.approx(list(F.min(axis=0)))
        assert all(b >= a - 1e-12 for a, b in zip(h["hypervolume"], h["hypervolume"][1:]))
        assert h["hypervolume"][-1] == pytest.approx(st.hypervolume)
        # the trial table: the front's designs, sorted by the chosen column
        assert sorted(p.table_ids) == sorted(int(r["id"]) for r in p.front)
        p.sort_by.value = "f2"
        p.descending.value = True
        f2 = {int(r["id"]): r["outputs"]["f2"] for r in p.front}
        assert [f2[i] for i in p.table_ids] == sorted(f2.values(), reverse=True)
        assert list(p.point.options[1:]) == [str(i) for i in p.table_ids]
        with pytest.raises(ValueError, match="sort column"):
            bridge.trial_rows(p.front, ["f1"], "nope")
        # parallel coordinates over every evaluated design; a pick there is the Study's selection
        wait_until(lambda: ins.pc_fig is not None, "the parallel coordinates")
        dims = ins.pc_fig.data[0].dimensions
        assert [d.label for d in dims] == ["x1", "x2", "x3", "f1", "f2"]
        assert len(dims[0].values) == len([r for r in st.records if r["status"] == "ok" and r.get("outputs")])
        rid = p.table_ids[-1]
        ins.pc_pick.value = str(rid)
        wait_until(lambda: p.selected_id == rid, "the Study tab follows the pick")
        assert app.session.ui["study_selected"] == rid and p.point.value == str(rid)
        assert f"| ▶ | {rid} |" in p.table_md.content
        assert tuple(p._nodes[rid].color) == (230, 30, 30)                     # the red sphere
        colors = list(ins.pc_fig.data[0].line.color)
        ids = [int(r["id"]) for r in st.records if r["status"] == "ok" and r.get("outputs")]
        assert colors[ids.index(rid)] == 1.0 and sum(colors) == 1.0           # one red line: the same design
        # and a sphere click (Study's select) moves the parallel coordinates' red line
        other = p.table_ids[0]
        p.select(other)
        wait_until(lambda: list(ins.pc_fig.data[0].line.color)[ids.index(other)] == 1.0, "the red line moved")
        assert ins.pc_pick.value == str(other)
    finally:
        app.stop()
