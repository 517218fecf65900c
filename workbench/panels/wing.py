"""Wing tab: the ornithopter wing (or benchtop rig) in 3D — body, shoulder, LES, DS and the
LES–DS interface — with compliant joints added, moved along either spar and edited
(stiffness matrix, contact angle, asymmetry, mass, length). Every edit is checked by
``geometry.wing.WingLayout``; an invalid placement is refused with its reason and the
controls go back to the last valid layout."""
from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from .. import actions, bridge

if TYPE_CHECKING:  # pragma: no cover
    from ..app import PanelContext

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


class WingPanel:
    """Owns the wing controls; draws through the shared wing view. ``layout`` is the current WingLayout."""

    def __init__(self, ctx: "PanelContext") -> None:
        self.ctx = ctx
        gui = ctx.gui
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
        self.view = ctx.views["wing"]
        self._cj_designs = None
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
        self.use_ccm.on_click(lambda _: self.use_designer_ccm())
        ctx.on_session(self._on_session)

    @staticmethod
    def _cj_presets():
        from geometry.joint import CJ_PRESETS
        return CJ_PRESETS

    # ------------------------------------------------------------------ session
    def _on_session(self, session, changed: frozenset) -> None:
        if "wing" in changed or ("results" in changed and self.layout is not None and bridge.cj_stresses(
                session.wing, session.ui.get("cj_designs"), session.results) != self.view.stress) or ("ui" in changed and self.layout is not None
                                 and session.ui.get("cj_designs") != self._cj_designs):
            self.load(session)

    def load(self, session) -> None:
        """Show the session's wing (inside ``programmatic``)."""
        if not self.available or session.wing is None:
            return
        self.layout = bridge.layout_from_dict(session.wing)
        p = session.presets.get("wing")
        self.preset.value = p if p in self.preset.options else "custom"
        sel = int(session.ui.get("selected_cj", 0))
        self._refresh(select=sel)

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
        self.ctx.change(wing=layout.to_dict(), presets={**self.ctx.session.presets, "wing": preset})
        return True

    def _refuse(self, reason: str) -> None:
        self.last_error = reason
        self.reason.content = f"**Refused:** {reason}"
        self.ctx.notify("Placement refused", reason, color="red", seconds=8.0)
        self._refresh(select=self.selected)  # controls back to the last valid layout

    def _try(self, build, select: int | None) -> bool:
        self.ctx.show_view("Wing")
        try:
            layout = build()
        except ValueError as e:
            self._refuse(str(e))
            return False
        self._commit(layout)
        self._set_preset_custom()
        self._refresh(select=select)
        self.ctx.set_ui(selected_cj=self.selected or 0)
        return True

    def _set_preset_custom(self) -> None:
        with self.ctx.programmatic():
            self.preset.value = "custom"

    def _on_preset(self, _) -> None:
        if self.ctx.applying or self.preset.value == "custom":
            return
        self.ctx.show_view("Wing")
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
        if self.ctx.applying:
            return
        self._fill_editor()
        if self.selected is not None:
            self.ctx.set_ui(selected_cj=self.selected)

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
        if self.ctx.applying:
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
        if self.ctx.applying or self.cj_preset.value == "—":
            return
        i = self.selected
        name = self.cj_preset.value
        cj = self._cj_presets()[name]
        with self.ctx.programmatic():
            self.cj_preset.value = "—"
        if i is None:
            self.add_cj(cj=cj)
            return
        def build():
            pl = list(self.layout.placements)
            pl[i] = self.wm.CJPlacement(pl[i].spar, pl[i].center_frac, cj)
            return self.layout.with_placements(pl)
        self._try(build, select=i)

    def use_designer_ccm(self, mesh: str = "default", steps: int = 10):
        """"Use the CCM from the designer": the FE of the session's design → CJ of the selected
        placement (:func:`workbench.actions.make_compliant_joint`); returns the job or None."""
        return actions.make_compliant_joint(self.ctx, mesh, steps, on_result=lambda _: self.load(self.ctx.session))

    # ------------------------------------------------------------------ display
    def _refresh(self, select: int | None = None) -> None:
        lay = self.layout
        if lay is None:
            return
        labels = tuple(f"{k + 1}: {p.cj.name or 'CJ'} on {p.spar.upper()} at {100 * p.center_frac:.1f}%"
                       for k, p in enumerate(lay.placements)) or ("(none)",)
        with self.ctx.programmatic():
            self.cj_select.options = labels
            if lay.placements:
                k = 0 if select is None else min(max(select, 0), len(lay.placements) - 1)
                self.cj_select.value = labels[k]
            else:
                self.cj_select.value = "(none)"
            self.spar.options = ("les",) if lay.kind == "benchtop" else ("les", "ds")
            self._fill_editor()
        kind = "benchtop rig (clamped body, LES only)" if lay.kind == "benchtop" else "full wing (LES + DS)"
        self.summary.content = (f"**{lay.name or 'custom layout'}** — {kind}; LES {lay.les.length_m * 1e3:.0f} mm"
                                + ("" if lay.ds is None else f", DS {lay.ds.length_m * 1e3:.0f} mm")
                                + f"; {len(lay.placements)} CJ(s), {lay.cj_mass_kg * 1e3:.1f} g; driver "
                                f"{lay.driver.frequency_hz:.2f} Hz ± {math.degrees(lay.driver.amplitude_rad):.1f}°")
        self.draw()

    def _fill_editor(self) -> None:
        i = self.selected
        with self.ctx.programmatic():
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

    def draw(self) -> None:
        """Draw the layout at rest in the shared wing view: body, spar tubes, membrane, the CJs as
        their CCM solids (when the session knows their design) or labelled joints, both wings."""
        s = self.ctx.session
        self._cj_designs = s.ui.get("cj_designs")
        self.view.show_layout(self.layout, bridge.cj_solids(self.layout.to_dict(), s.ui.get("cj_designs")),
                              bridge.cj_stresses(self.layout.to_dict(), s.ui.get("cj_designs"), s.results))
