"""Wing tab: the ornithopter wing (or benchtop rig) in 3D — body, shoulder, LES, DS and the
LES–DS interface — with compliant joints added, moved along either spar and edited
(stiffness matrix, contact angle, asymmetry, mass, length). Every edit is checked by
``geometry.wing.WingLayout``; an invalid placement is refused with its reason and the
controls go back to the last valid layout."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .. import bridge

if TYPE_CHECKING:  # pragma: no cover
    from ..app import WorkbenchApp

#: CJ editor fields: (label, key, initial) in GUI units.
CJ_FIELDS = (
    ("kφφ bending (N·m/rad)", "k_phiphi", 4.3),
    ("kθθ twist (N·m/rad)", "k_thetatheta", 5.4),
    ("kψψ sweep (N·m/rad)", "k_psipsi", 2.7),
    ("kθφ twist–bend (N·m/rad)", "k_thetaphi", 1.2),
    ("kψφ sweep–bend (N·m/rad)", "k_psiphi", 2.5),
    ("ka,φφ after contact (%)", "ka_pct", 393.0),
    ("φsc contact angle (°)", "phi_sc_deg", 0.05),
    ("β damping (s)", "beta_s", 0.0014),
    ("mass (g)", "mass_g", 0.0),
    ("length (mm)", "length_mm", 0.0),
)


def _quat_y_to(d: np.ndarray) -> tuple[float, float, float, float]:
    """wxyz rotating +y onto unit vector d."""
    y = np.array([0.0, 1.0, 0.0])
    d = d / np.linalg.norm(d)
    c = float(np.dot(y, d))
    axis = np.cross(y, d)
    s = float(np.linalg.norm(axis))
    if s < 1e-12:
        return (1.0, 0.0, 0.0, 0.0) if c > 0 else (0.0, 0.0, 0.0, 1.0)
    ang = math.atan2(s, c)
    axis = axis / s
    return (math.cos(ang / 2), *(math.sin(ang / 2) * axis))


class WingPanel:
    """Owns the wing controls and the ``/wing`` scene node. ``layout`` is the current WingLayout."""

    def __init__(self, app: "WorkbenchApp") -> None:
        self.app = app
        gui = app.server.gui
        self.wm = bridge.wing_module()
        self.available = self.wm is not None
        self.layout = None
        self.last_error: str | None = None
        presets = ("custom",) + bridge.layout_presets()
        self.preset = gui.add_dropdown("Layout preset", presets, initial_value="custom",
                                       hint="full wing (LES + DS) or a benchtop rig (clamped, LES only)")
        self.summary = gui.add_markdown("")
        self.cj_select = gui.add_dropdown("Compliant joint", ("(none)",), initial_value="(none)")
        self.add_btn = gui.add_button("Add CJ")
        self.remove_btn = gui.add_button("Remove CJ", color="gray")
        with gui.add_folder("Selected CJ") as self.cj_folder:
            self.cj_preset = gui.add_dropdown("Load CJ preset", ("—",) + tuple(sorted(self._cj_presets())),
                                              initial_value="—")
            self.spar = gui.add_dropdown("Spar", ("les", "ds"), initial_value="les")
            self.pos = gui.add_slider("Centre (% of spar reach)", min=0.0, max=100.0, step=0.1, initial_value=42.0)
            self.fields = {key: gui.add_number(label, initial_value=init, step=1e-4 if key == "beta_s" else 0.01)
                           for label, key, init in CJ_FIELDS}
            self.use_ccm = gui.add_button("Use the CCM from the designer", color="gray",
                                          hint="runs the FE (workbench cj) on the designer's CCM as a background job")
        self.reason = gui.add_markdown("")
        self.node = app.server.scene.add_frame("/wing", show_axes=False)
        self._cj_handles: list = []
        self._static: dict = {}
        if not self.available:
            self.summary.content = "The wing layout module is not available in this build."
            for h in (self.preset, self.cj_select, self.add_btn, self.remove_btn, self.spar, self.pos,
                      self.cj_preset, self.use_ccm, *self.fields.values()):
                h.disabled = True
            return
        self.preset.on_update(self._on_preset)
        self.cj_select.on_update(self._on_select)
        self.add_btn.on_click(lambda _: self.add_cj())
        self.remove_btn.on_click(lambda _: self.remove_cj())
        self.cj_preset.on_update(self._on_cj_preset)
        self.spar.on_update(self._on_edit)
        self.pos.on_update(self._on_edit)
        for h in self.fields.values():
            h.on_update(self._on_edit)
        self.use_ccm.on_click(lambda _: self._use_ccm())

    @staticmethod
    def _cj_presets():
        from geometry.joint import CJ_PRESETS
        return CJ_PRESETS

    # ------------------------------------------------------------------ session
    def load(self, session) -> None:
        if not self.available or session.wing is None:
            return
        self.layout = bridge.layout_from_dict(session.wing)
        p = session.presets.get("wing")
        self.preset.value = p if p in self.preset.options else "custom"
        sel = int(session.ui.get("selected_cj", 0))
        self._refresh(select=sel)

    def set_visible(self, visible: bool) -> None:
        self.node.visible = visible

    @property
    def selected(self) -> int | None:
        v = self.cj_select.value
        if v == "(none)":
            return None
        return int(v.split(":")[0]) - 1

    # ------------------------------------------------------------------ edits
    def _commit(self, layout, preset: str | None = None) -> bool:
        """Accept a new layout (already validated) into the session and the scene."""
        self.layout = layout
        self.last_error = None
        self.reason.content = ""
        self.app.update_session(wing=layout.to_dict(), presets={**self.app.session.presets, "wing": preset})
        return True

    def _refuse(self, reason: str) -> None:
        self.last_error = reason
        self.reason.content = f"**Refused:** {reason}"
        self.app.notify("Placement refused", reason, color="red", seconds=8.0)
        self._refresh(select=self.selected)  # controls back to the last valid layout

    def _try(self, build, select: int | None) -> bool:
        self.app.show_view("Wing")
        try:
            layout = build()
        except ValueError as e:
            self._refuse(str(e))
            return False
        self._commit(layout)
        self._set_preset_custom()
        self._refresh(select=select)
        self.app.set_ui(selected_cj=self.selected or 0)
        return True

    def _set_preset_custom(self) -> None:
        self.app._applying += 1
        try:
            self.preset.value = "custom"
        finally:
            self.app._applying -= 1

    def _on_preset(self, _) -> None:
        if self.app.applying or self.preset.value == "custom":
            return
        self.app.show_view("Wing")
        layout = self.wm.layout_preset(self.preset.value)
        self._commit(layout, preset=self.preset.value)
        self._refresh(select=0)

    def add_cj(self, spar: str = "les", center_frac: float | None = None, cj=None) -> bool:
        """Add a CJ (default: a copy of the selected one, or the GA10-41 CJ) at a free spot."""
        if cj is None:
            i = self.selected
            cj = self.layout.placements[i].cj if i is not None else self._cj_presets()["ga10-41"]
        if center_frac is None:
            center_frac = self._free_spot(spar, cj)
        n = len(self.layout.placements)
        return self._try(lambda: self.layout.with_placements(
            (*self.layout.placements, self.wm.CJPlacement(spar, center_frac, cj))), select=n)

    def _free_spot(self, spar: str, cj) -> float:
        reach = self.layout.reach_m(spar)
        for frac in np.linspace(0.5, 0.95, 10).tolist() + np.linspace(0.45, 0.1, 8).tolist():
            try:
                self.layout.with_placements((*self.layout.placements, self.wm.CJPlacement(spar, frac, cj)))
                return float(frac)
            except ValueError:
                continue
        return 0.5 if reach > 0 else 0.5

    def remove_cj(self) -> None:
        i = self.selected
        if i is None:
            return
        pl = list(self.layout.placements)
        del pl[i]
        self._try(lambda: self.layout.with_placements(pl), select=max(0, i - 1))

    def _on_select(self, _) -> None:
        if self.app.applying:
            return
        self._fill_editor()
        if self.selected is not None:
            self.app.set_ui(selected_cj=self.selected)

    def _cj_from_editor(self, base):
        from geometry.joint import CompliantJoint, ks_matrix
        f = {k: float(h.value) for k, h in self.fields.items()}
        ks = np.array(base.ks_nm_per_rad, dtype=float).copy()
        ks[:] = ks_matrix(f["k_phiphi"], f["k_thetatheta"], f["k_psipsi"], f["k_thetaphi"], f["k_psiphi"],
                          -ks[0, 1], -ks[0, 2], -ks[1, 2], -ks[2, 1])
        ka = np.array(base.ka_rel, dtype=float).copy()
        ka[0, 0] = f["ka_pct"] / 100.0
        return CompliantJoint(ks, ka_rel=ka, phi_sc_rad=math.radians(f["phi_sc_deg"]), beta_s=f["beta_s"],
                              mass_kg=f["mass_g"] / 1000.0, length_m=f["length_mm"] / 1000.0,
                              q_sc_rad=base.q_sc_rad, name=base.name)

    def _on_edit(self, _) -> None:
        if self.app.applying:
            return
        i = self.selected
        if i is None:
            return
        def build():
            old = self.layout.placements[i]
            cj = self._cj_from_editor(old.cj)
            pl = list(self.layout.placements)
            pl[i] = self.wm.CJPlacement(self.spar.value, float(self.pos.value) / 100.0, cj)
            return self.layout.with_placements(pl)
        self._try(build, select=i)

    def move_cj(self, index: int, spar: str, center_frac: float) -> bool:
        """Move CJ ``index`` (API used by tests and scripts; same checks as the GUI)."""
        def build():
            pl = list(self.layout.placements)
            pl[index] = self.wm.CJPlacement(spar, center_frac, pl[index].cj)
            return self.layout.with_placements(pl)
        return self._try(build, select=index)

    def _on_cj_preset(self, _) -> None:
        if self.app.applying or self.cj_preset.value == "—":
            return
        i = self.selected
        name = self.cj_preset.value
        cj = self._cj_presets()[name]
        self.app._applying += 1
        try:
            self.cj_preset.value = "—"
        finally:
            self.app._applying -= 1
        if i is None:
            self.add_cj(cj=cj)
            return
        def build():
            pl = list(self.layout.placements)
            pl[i] = self.wm.CJPlacement(pl[i].spar, pl[i].center_frac, cj)
            return self.layout.with_placements(pl)
        self._try(build, select=i)

    def _use_ccm(self, mesh: str = "default", steps: int = 10, on_result=None, on_error=None):
        """Run "make compliant joint" (bridge.cj_job: the designer's CCM through the FE and
        solvers.fe.cj) as a job; its CJ replaces the selected placement's. ``on_result(result)``
        is called with the job's result after the CJ is placed (the FE tab shows its numbers),
        ``on_error(job)`` when the job did not finish. Returns the job, or None when nothing can be done."""
        fn = bridge.cj_job_available()
        if not fn:
            self.app.notify("Not available yet", "turning the designer's CCM into a CJ needs the FE solver "
                            "(solvers.fe), which is not in this build", color="yellow")
            return None
        i = self.selected
        design = self.app.session.design
        if i is None or design is None:
            self.app.notify("Nothing to replace", "select a CJ and design a CCM first", color="yellow")
            return None

        def done(job) -> None:
            if job.state.value != "done":
                if on_error is not None:
                    on_error(job)
                return
            from geometry.joint import CompliantJoint
            res = job.result
            cj = CompliantJoint.from_dict(res["joint"] if "joint" in res else res)
            def build():
                pl = list(self.layout.placements)
                pl[i] = self.wm.CJPlacement(pl[i].spar, pl[i].center_frac, cj)
                return self.layout.with_placements(pl)
            self._try(build, select=i)
            if on_result is not None:
                on_result(res)
        return self.app.submit(bridge.cj_job, design, mesh, int(steps), name="CJ from the designer's CCM (FE)",
                               on_done=done)

    # ------------------------------------------------------------------ display
    def _refresh(self, select: int | None = None) -> None:
        lay = self.layout
        if lay is None:
            return
        labels = tuple(f"{k + 1}: {p.cj.name or 'CJ'} on {p.spar.upper()} at {100 * p.center_frac:.1f}%"
                       for k, p in enumerate(lay.placements)) or ("(none)",)
        self.app._applying += 1
        try:
            self.cj_select.options = labels
            if lay.placements:
                k = 0 if select is None else min(max(select, 0), len(lay.placements) - 1)
                self.cj_select.value = labels[k]
            else:
                self.cj_select.value = "(none)"
            self.spar.options = ("les",) if lay.kind == "benchtop" else ("les", "ds")
            self._fill_editor()
        finally:
            self.app._applying -= 1
        kind = "benchtop rig (clamped body, LES only)" if lay.kind == "benchtop" else "full wing (LES + DS)"
        self.summary.content = (f"**{lay.name or 'custom layout'}** — {kind}; LES {lay.les.length_m * 1e3:.0f} mm"
                                + ("" if lay.ds is None else f", DS {lay.ds.length_m * 1e3:.0f} mm")
                                + f"; {len(lay.placements)} CJ(s), {lay.cj_mass_kg * 1e3:.1f} g; driver "
                                f"{lay.driver.frequency_hz:.2f} Hz ± {math.degrees(lay.driver.amplitude_rad):.1f}°")
        self.draw()

    def _fill_editor(self) -> None:
        i = self.selected
        self.app._applying += 1
        try:
            for h in (self.spar, self.pos, self.remove_btn, self.use_ccm, *self.fields.values()):
                h.disabled = i is None
            if i is None:
                return
            p = self.layout.placements[i]
            cj = p.cj
            self.spar.value = p.spar
            self.pos.value = round(100.0 * p.center_frac, 1)
            vals = {"k_phiphi": cj.k_phiphi, "k_thetatheta": cj.k_thetatheta, "k_psipsi": cj.k_psipsi,
                    "k_thetaphi": cj.k_thetaphi, "k_psiphi": cj.k_psiphi, "ka_pct": 100.0 * cj.ka_phiphi,
                    "phi_sc_deg": math.degrees(cj.phi_sc_rad), "beta_s": cj.beta_s,
                    "mass_g": cj.mass_kg * 1e3, "length_mm": cj.length_m * 1e3}
            for k, v in vals.items():
                self.fields[k].value = round(float(v), 6)
        finally:
            self.app._applying -= 1

    def set_static_visible(self, visible: bool) -> None:
        """Show/hide the drawn (driver angle 0) spars and CJs; the body stays."""
        for h in [*self._static.values(), *self._cj_handles]:
            h.visible = visible

    def draw(self) -> None:
        """Draw the layout at driver angle 0 (body frame, m): body, shoulder, LES, DS, interface, CJs."""
        lay = self.layout
        sc = self.app.server.scene
        for h in [*self._static.values(), *self._cj_handles]:
            h.remove()
        self._static, self._cj_handles = {}, []
        if getattr(self, "_clamp", None) is not None:
            self._clamp.remove()
            self._clamp = None
        sc.add_box("/wing/body", dimensions=(0.24, 0.05, 0.05), color=(150, 150, 160), opacity=0.6)
        wr = lay.wing_root
        les = np.array([lay.les_point(lay.spar_rod_start_m("les")), lay.les_point(lay.les_reach_m)])
        st = self._static
        st["shoulder"] = sc.add_line_segments("/wing/shoulder", np.array([[wr, les[0]]]), colors=(90, 90, 90),
                                              line_width=6.0)
        st["les"] = sc.add_line_segments("/wing/les", les[None], colors=(40, 40, 40), line_width=5.0)
        if lay.ds is not None:
            ds = np.array([lay.ds_root, lay.ds_point(lay.ds_reach_m)])
            st["ds"] = sc.add_line_segments("/wing/ds", ds[None], colors=(70, 70, 70), line_width=3.0)
            st["interface"] = sc.add_icosphere("/wing/interface", radius=0.006, color=(30, 120, 220),
                                               position=tuple(lay.interface_point))
        else:
            self._clamp = sc.add_box("/wing/clamp", dimensions=(0.04, 0.03, 0.04), color=(200, 120, 60), position=tuple(wr))
        for k, p in enumerate(lay.placements):
            s = p.center_frac * lay.reach_m(p.spar)
            if p.spar == "les":
                c, d = lay.les_point(s), lay.les_direction
            else:
                c, d = lay.ds_point(s), lay.ds_direction
            length = max(p.cj.length_m, 0.01)
            self._cj_handles.append(sc.add_box(f"/wing/cj{k}", dimensions=(0.0127, length, 0.0127),
                                               color=(230, 80, 60), position=tuple(c), wxyz=_quat_y_to(d)))
