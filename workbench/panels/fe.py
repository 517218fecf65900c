"""FE tab (issue 10): run the CCM FE (solvers.fe) on the designer's design as a background
job — upstroke, downstroke or both — and show the deformed solid coloured by von Mises
stress (legend in the panel), the moment–angle curves (plotly), peak stress against the
cutoff, and "Make compliant joint", which puts the FE's CJ into the Wing tab's selected
placement (``workbench.actions.make_compliant_joint``, as the Wing tab's "Use the CCM from the designer")."""
from __future__ import annotations

from typing import TYPE_CHECKING, Optional

import numpy as np

from .. import actions, bridge
from ..views.meshes import YIELD_CUTOFF_PA, stress_colors  # noqa: F401  (tests use fe.stress_colors)

if TYPE_CHECKING:  # pragma: no cover
    from ..app import PanelContext
    from ..jobs import Job

FE_GAP_M = 0.01            # the FE solid is drawn beside the designer's, this far apart along −y


class FePanel:
    def __init__(self, ctx: "PanelContext") -> None:
        self.ctx = ctx
        gui = ctx.gui
        self.available = bridge.fe_available() and bridge.ccm_module() is not None
        self.case = gui.add_dropdown("Load case", ("upstroke", "downstroke", "both"), initial_value="upstroke")
        self.mesh = gui.add_dropdown("Mesh", tuple(bridge.FE_MESHES), initial_value="default")
        self.steps = gui.add_number("Load steps", initial_value=10, min=1, max=200, step=1)
        self.run_btn = gui.add_button("Run FE", disabled=not self.available)
        self.show = gui.add_dropdown("Show case", ("(none)",), initial_value="(none)")
        self.scale = gui.add_slider("Displacement scale", min=1.0, max=20.0, step=1.0, initial_value=1.0)
        self.md = gui.add_markdown("" if self.available else "The FE solver (solvers.fe) is not in this build.")
        self.cj_btn = gui.add_button("Make compliant joint", disabled=not (self.available and bridge.cj_job_available()))
        self.cj_md = gui.add_markdown("")
        self.plots = gui.add_folder("Moment–angle")
        self._plot = None
        self._mesh_h = None
        self.job: Optional["Job"] = None
        self.cj_job: Optional["Job"] = None
        self.result: Optional[dict] = None
        self.cj_result: Optional[dict] = None
        self.run_btn.on_click(lambda _: self.run())
        self.cj_btn.on_click(lambda _: self.make_cj())
        self.show.on_update(lambda _: self._draw())
        self.scale.on_update(lambda _: self._draw())
        self.study_result: Optional[dict] = None   # the summary of an FE-study record shown (tests read it)
        ctx.on_session(self._on_session)

    def _on_session(self, session, changed: frozenset) -> None:
        """An FE result put into the session (a design picked in an FE study, or a file opened):
        show its numbers."""
        if "results" not in changed:
            return
        ref = session.results.get("fe")
        if ref is None or ref.get("kind") != "fe-study":
            return
        sm = ref.get("summary") or {}
        if sm.get("design") != session.design:
            return          # the designer's design is not that result's any more
        self.study_result = sm
        t = sm["tip_deg"]
        mesh = ("default" if all(v is None for v in sm["mesh_mm"]) else
                "global/hinge/gap " + "/".join("default" if v is None else f"{v:g}" for v in sm["mesh_mm"]) + " mm")
        self.md.content = (
            f"**FE result of design {sm['design_id']}** of study `{sm['study']}` ({sm['fidelity']} run, from its "
            f"archive): {sm['case']} {sm['moment_nm']:g} N·m bending + {sm['sweep_moment_nm']:g} N·m sweep, "
            f"{mesh} mesh, {sm['n_steps']} load steps.\n\n| case | φtip | θtip | ψtip | peak von Mises vs "
            f"{YIELD_CUTOFF_PA / 1e6:.0f} MPa |\n|---|---|---|---|---|\n| {sm['case']} | {t['phi']:.2f}° | "
            f"{t['theta']:.2f}° | {t['psi']:.2f}° | {sm['peak_von_mises_pa'] / 1e6:.1f} MPa "
            f"({100 * sm['peak_von_mises_pa'] / YIELD_CUTOFF_PA:.0f} % of the cutoff) |\n\nmass "
            f"{1e3 * sm['mass_kg']:.2f} g. *Run FE* shows its stress field.")

    def run(self) -> Optional["Job"]:
        if self.job is not None and not self.job.finished:
            return None
        design = self.ctx.session.design
        if design is None:
            self.md.content = "Design a CCM in the Designer first."
            return None
        self.md.content = "Meshing and solving…"

        def done(job) -> None:
            if job.state.value != "done":
                self.md.content = f"**FE {job.state.value}:** {job.error}"
                return
            self.result = r = job.result
            names = tuple(r["cases"])
            self.show.options = names
            self.show.value = names[0]
            rows = "\n".join(f"| {n} | {c['tip_deg']['phi']:.2f}° | {c['tip_deg']['theta']:.2f}° | "
                             f"{c['tip_deg']['psi']:.2f}° | {c['peak_von_mises_pa'] / 1e6:.1f} MPa "
                             f"({100 * c['peak_von_mises_pa'] / YIELD_CUTOFF_PA:.0f} % of the cutoff) | "
                             f"{'yes' if c['converged'] else '**no**'} |" for n, c in r["cases"].items())
            self.md.content = (f"| case | φtip | θtip | ψtip | peak von Mises vs {YIELD_CUTOFF_PA / 1e6:.0f} MPa | "
                               f"converged |\n|---|---|---|---|---|---|\n{rows}\n\nmass {r['mass_g']:.2f} g, "
                               f"{r['dofs']} DOF, {r['seconds']:.0f} s ({r['backend']})")
            self._draw()
            self._curves()
            self.ctx.show_view("CCM")
            self._frame_both()

        self.job = self.ctx.submit(bridge.run_fe_job, design, self.case.value, self.mesh.value, int(self.steps.value),
                                   name=f"CCM FE, {self.case.value}", on_done=done)
        return self.job

    def make_cj(self) -> Optional["Job"]:
        """"Make compliant joint": the FE (this tab's mesh and load steps) of the designer's CCM →
        CJ (solvers.fe.cj) as a job; the CJ goes into the Wing tab's selected placement."""
        if self.cj_job is not None and not self.cj_job.finished:
            return None
        self.cj_md.content = (f"Making the compliant joint: FE of bending ±, twist and sweep "
                              f"({self.mesh.value} mesh, {int(self.steps.value)} load steps)…")
        def failed(j) -> None:
            self.cj_md.content = f"**Compliant joint {j.state.value}:** {j.error}"

        job = actions.make_compliant_joint(self.ctx, mesh=self.mesh.value, steps=int(self.steps.value),
                                           on_result=self._show_cj, on_error=failed)
        if job is None:
            self.cj_md.content = "Select a CJ in the Wing tab and design a CCM first."
            return None
        self.cj_job = job
        return job

    def _show_cj(self, res: dict) -> None:
        self.cj_result = res
        j, f = res["joint"], res["fit"]
        ks = np.asarray(j["ks_nm_per_rad"], float)
        sel = int(self.ctx.session.ui.get("selected_cj", 0))
        self.cj_md.content = (f"**Compliant joint → Wing CJ {sel + 1}**: "
                              f"kφφ {ks[0, 0]:.4g}, kθθ {ks[1, 1]:.4g}, kψψ {ks[2, 2]:.4g} N·m/rad, "
                              f"ka {f['ka_rel']:.3g}, φsc {np.degrees(f['phi_sc_rad']):.2f}° "
                              f"(bilinear fit R² {f['r2']:.4f}, eq. 3.26), mass {1e3 * j['mass_kg']:.2f} g")

    def _draw(self) -> None:
        import trimesh
        r = self.result
        if r is None or self.show.value not in r.get("fields", {}):
            return
        f = r["fields"][self.show.value]
        vmax = max(float(np.max(f["nodal_von_mises_pa"])), 1.0)
        pts = r["points_m"] + float(self.scale.value) * f["displacement_m"]
        cols = stress_colors(f["nodal_von_mises_pa"], vmax)
        self.drawn_vertices_m, self.drawn_colors = pts, cols
        faces = np.asarray(r["faces"])
        # both windings: the FE's boundary triangles are not consistently oriented, and one-sided
        # rendering would show holes
        tm = trimesh.Trimesh(pts, np.vstack([faces, faces[:, ::-1]]),
                             vertex_colors=np.c_[cols, np.full(len(cols), 255, np.uint8)], process=False)
        if self._mesh_h is not None:
            self._mesh_h.remove()
        # beside the designer's solid (−y by its length + 10 mm), so the undeformed part stays in view
        self._mesh_h = self.ctx.scene.add_mesh_trimesh("/ccm/fe", tm, position=tuple(self._offset()))
        self._legend = (f"\n\nColour: nodal von Mises, blue 0 → green → yellow → red "
                        f"{vmax / 1e6:.1f} MPa (the case's peak nodal value).")
        if "Colour:" not in self.md.content:
            self.md.content += self._legend

    def _offset(self) -> np.ndarray:
        """Where the FE solid is drawn: −y by the part's length (along y) + 10 mm."""
        pts = np.asarray(self.result["points_m"], float)
        return np.array([0.0, -(float(np.ptp(pts[:, 1])) + FE_GAP_M), 0.0])

    def _frame_both(self) -> None:
        """Point every tab's camera at the designer's solid and the FE solid beside it."""
        r = self.result
        if r is None:
            return
        pts = np.asarray(r["points_m"], float)
        off = self._offset()
        lo = np.minimum(pts.min(axis=0) + off, pts.min(axis=0))
        hi = np.maximum(pts.max(axis=0) + off, pts.max(axis=0))
        centre = 0.5 * (lo + hi)
        d = 1.3 * float(np.linalg.norm(hi - lo))
        view = np.array([0.55, -0.45, -0.7])
        pos = centre + d * view / np.linalg.norm(view)
        for c in list(self.ctx.server.get_clients().values()):
            try:
                c.camera.position = tuple(float(v) for v in pos)
                c.camera.look_at = tuple(float(v) for v in centre)
            except Exception:  # a tab that left
                pass

    def _curves(self) -> None:
        import plotly.graph_objects as go
        r = self.result
        fig = go.Figure()
        for n, c in r["cases"].items():
            cur = np.asarray(c["curve"], float)
            fig.add_trace(go.Scatter(x=cur[:, 1], y=cur[:, 0], mode="lines+markers", name=f"{n} φ"))
        fig.update_layout(xaxis_title="tip rotation φ (deg)", yaxis_title="moment (N·m)",
                          margin=dict(l=50, r=10, t=10, b=40), height=300)
        if self._plot is not None:
            self._plot.remove()
        with self.plots:
            self._plot = self.ctx.gui.add_plotly(fig, aspect=1.4)

