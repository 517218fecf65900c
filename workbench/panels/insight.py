"""Insight tab (issue 10): what the study's designs say — random-forest importance per
objective and its out-of-bag curve, a scatter matrix of inputs against objectives, and
the sensitivity table (eq. 6.1) around the design selected in the APOF browser. Heavy
parts (forests, model runs) are background jobs; numbers come from solvers.insight."""
from __future__ import annotations

from typing import TYPE_CHECKING, Optional

import numpy as np
import viser.uplot as uplot

from .. import bridge

if TYPE_CHECKING:  # pragma: no cover
    from ..app import PanelContext
    from ..jobs import Job


class InsightPanel:
    def __init__(self, ctx: "PanelContext") -> None:
        self.ctx = ctx
        gui = ctx.gui
        self.info = gui.add_markdown("Uses the study loaded in the **Study** tab.")
        self.trees = gui.add_number("Trees", initial_value=100, min=5, max=2000, step=5)
        self.forest_btn = gui.add_button("Forest importance")
        self.forest_md = gui.add_markdown("")
        self.matrix_btn = gui.add_button("Matrix plot")
        self.delta = gui.add_number("Sensitivity step δ (relative)", initial_value=0.05, min=-0.5, max=0.5, step=0.01)
        self.sens_btn = gui.add_button("Sensitivity around the selected design")
        self.sens_md = gui.add_markdown("")
        self.plots = gui.add_folder("Insight plots")
        with gui.add_folder("Parallel coordinates"):
            self.pc_md = gui.add_markdown("Every evaluated design of the study; the selected one in red.")
            self.pc_pick = gui.add_dropdown("Select trial", ("(none)",), initial_value="(none)",
                                            hint="the same selection as the APOF spheres and the trial table")
        self._pc = None
        self._pc_key = None
        self.pc_fig = None             # the parallel-coordinates figure shown (tests read it)
        self.pc_pick.on_update(self._on_pick)
        ctx.subscribe("study", lambda _: self._parallel())
        ctx.on_session(lambda s, changed: self._parallel() if "ui" in changed else None)
        self._oob = None
        self._matrix = None
        self.forest_job: Optional["Job"] = None
        self.sens_job: Optional["Job"] = None
        self.forest_result: Optional[dict] = None
        self.sens_result: Optional[dict] = None
        self.forest_btn.on_click(lambda _: self._guard(self.run_forests))
        self.matrix_btn.on_click(lambda _: self._guard(self.matrix))
        self.sens_btn.on_click(lambda _: self._guard(self.run_sensitivity))

    def _on_pick(self, _) -> None:
        if self.ctx.applying or self.pc_pick.value == "(none)":
            return
        self.ctx.set_ui(study_selected=int(self.pc_pick.value))   # the Study tab hears it and loads the design
        self._parallel()

    def _parallel(self) -> None:
        """Parallel coordinates (plotly) over the variables and objectives of every evaluated design;
        the selected design (session ``ui.study_selected``) is the red line."""
        st = self.ctx.latest("study")
        if st is None or st.state is None or st.spec is None:
            return
        recs = [r for r in st.state.records if r["status"] == "ok" and r.get("outputs")]
        sel = self.ctx.session.ui.get("study_selected")
        key = (len(recs), sel, id(st.spec))
        if key == self._pc_key or not recs:
            return
        self._pc_key = key
        import plotly.graph_objects as go
        names = [v.name for v in st.spec.variables]
        dims = [dict(label=n, values=[float(r["inputs"][n]) for r in recs],
                     range=[float(v.lower), float(v.upper)]) for n, v in zip(names, st.spec.variables)]
        dims += [dict(label=o, values=[float(r["outputs"][o]) for r in recs]) for o in st.objectives]
        is_sel = [1.0 if sel is not None and int(r["id"]) == int(sel) else 0.0 for r in recs]
        # the panel is narrow and a study has ~10–20 axes: labels turned 60° above the axes, small ticks
        fig = go.Figure(go.Parcoords(dimensions=dims, line=dict(color=is_sel, cmin=0, cmax=1,
                                                                colorscale=[[0, "#9aa5b1"], [1, "#d62728"]]),
                                     labelangle=-60, labelside="top", labelfont=dict(size=10),
                                     tickfont=dict(size=8), rangefont=dict(size=7)))
        fig.update_layout(margin=dict(l=30, r=30, t=110, b=15), height=400)
        self.pc_fig = fig
        if self._pc is not None:
            self._pc.remove()
        with self.plots:
            self._pc = self.ctx.gui.add_plotly(fig, aspect=1.8)
        with self.ctx.programmatic():
            opts = ("(none)",) + tuple(str(int(r["id"])) for r in recs)
            self.pc_pick.options = opts
            self.pc_pick.value = str(int(sel)) if sel is not None and str(int(sel)) in opts else "(none)"
        self.pc_md.content = (f"{len(recs)} evaluated designs over {len(names)} variables and "
                              f"{len(st.objectives)} objectives" + (f"; design **{sel}** in red." if sel is not None
                                                                     else "."))

    def _guard(self, fn) -> None:
        try:
            fn()
        except ValueError as e:
            self.info.content = f"**Refused:** {e}"

    def _study(self):
        """The study the Study tab published (``bridges.study.LoadedStudy``), with records."""
        st = self.ctx.latest("study")
        if st is None or st.spec is None or st.state is None or not st.state.records:
            raise ValueError("load (and run) a study in the Study tab first")
        return st

    def run_forests(self) -> "Job":
        st = self._study()
        recs = [r for r in st.state.records if r["status"] == "ok" and r.get("outputs")]
        objs = list(st.objectives)
        self.forest_md.content = f"Growing forests on {len(recs)} designs…"

        def done(job) -> None:
            if job.state.value != "done":
                self.forest_md.content = f"**Forests {job.state.value}:** {job.error}"
                return
            self.forest_result = r = job.result
            head = "| variable | " + " | ".join(r["objectives"]) + " |\n|---|" + "---|" * len(r["objectives"])
            body = "\n".join(f"| {v} | " + " | ".join(f"{r['importance'][o][v]:.3f}" for o in r["objectives"]) + " |"
                             for v in r["variables"])
            self.forest_md.content = f"Importance (impurity, sums to 1 per objective)\n\n{head}\n{body}"
            colors = ["#d62728", "#1f77b4", "#2ca02c", "#9467bd", "#ff7f0e"]
            series = [uplot.Series(label="trees")] + [uplot.Series(label=o, stroke=colors[k % 5], width=1.5)
                                                     for k, o in enumerate(r["objectives"])]
            data = tuple(np.asarray(d, float) for d in [r["n_trees"]] + [r["oob_error"][o] for o in r["objectives"]])
            if self._oob is not None:
                self._oob.remove()
            with self.plots:
                self._oob = self.ctx.gui.add_uplot(data, tuple(series), title="Out-of-bag error (1 − R²)",
                                                          aspect=1.6, scales={"x": {"time": False}})

        self.forest_job = self.ctx.submit(bridge.forests_job, recs, objs, int(self.trees.value), name="forests",
                                          on_done=done)
        return self.forest_job

    def matrix(self) -> None:
        import plotly.graph_objects as go
        from solvers.insight import matrix_plot_data
        st = self._study()
        objs = list(st.objectives)
        m = matrix_plot_data([r for r in st.state.records if r["status"] == "ok"], objs)
        if not m["values"]:
            raise ValueError("no evaluated designs yet")
        vals = np.asarray(m["values"], float)
        cols = m["columns"][:8]
        fig = go.Figure(go.Splom(dimensions=[dict(label=c, values=vals[:, k]) for k, c in enumerate(cols)],
                                 marker=dict(size=3, color=vals[:, len(m["columns"]) - 1], colorscale="Viridis"),
                                 diagonal_visible=False, showupperhalf=False))
        fig.update_layout(margin=dict(l=30, r=10, t=10, b=30), height=520)
        if self._matrix is not None:
            self._matrix.remove()
        with self.plots:
            self._matrix = self.ctx.gui.add_plotly(fig, aspect=1.0)

    def run_sensitivity(self) -> "Job":
        st = self._study()
        rec = st.record(self.ctx.session.ui.get("study_selected"))
        if rec is None:
            raise ValueError("select a design in the APOF browser first")
        self.sens_md.content = f"Running {len(rec['inputs']) + 1} model runs around design {rec['id']}…"

        def done(job) -> None:
            if job.state.value != "done":
                self.sens_md.content = f"**Sensitivity {job.state.value}:** {job.error}"
                return
            self.sens_result = s = job.result
            outs = list(next(iter(s.values())))
            head = "| ∂y/∂x | " + " | ".join(outs) + " |\n|---|" + "---|" * len(outs)
            body = "\n".join(f"| {v} | " + " | ".join(f"{s[v][o]:.4g}" for o in outs) + " |" for v in s)
            self.sens_md.content = f"Sensitivity around design {rec['id']} (eq. 6.1)\n\n{head}\n{body}"

        self.sens_job = self.ctx.submit(bridge.sensitivity_job, st.spec.family, dict(st.spec.family_params),
                                        dict(rec["inputs"]), float(self.delta.value),
                                        {v.name: (v.lower, v.upper) for v in st.spec.variables}, name="sensitivity",
                                        on_done=done)
        return self.sens_job
