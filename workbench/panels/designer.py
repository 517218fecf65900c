"""CCM designer tab: BTSCM/FSCM, a slider per parameter within its bounds, the solid
re-built live (geometry.ccm on manifold3d) with length, mass and validity; invalid
combinations explained in words (no broken mesh); export STL / 3MF / GLB."""
from __future__ import annotations

import math
import threading
import time
from typing import TYPE_CHECKING

from .. import bridge

if TYPE_CHECKING:  # pragma: no cover
    from ..app import PanelContext

SOLID_NODE = "/ccm/solid"


class DesignerPanel:
    """Owns the design controls and the ``/ccm`` scene node.

    ``mesh_version`` counts meshes sent to the scene; ``last_view`` is the last
    valid :class:`workbench.bridge.SolidView`; ``last_error`` the last refusal text.
    """

    def __init__(self, ctx: "PanelContext") -> None:
        self.ctx = ctx
        gui = ctx.gui
        self.available = bridge.ccm_module() is not None
        presets = ("custom",) + bridge.design_presets()
        self.preset = gui.add_dropdown("Preset", presets, initial_value="custom")
        self.kind = gui.add_dropdown("Kind", ("btscm", "fscm"), initial_value="fscm",
                                     hint="BTSCM: planar; FSCM: features rotated about the spar by ϑa")
        self.sliders = {}
        for label, key, unit, lo, hi, step in bridge.DESIGN_SLIDERS:
            self.sliders[key] = gui.add_slider(f"{label} ({unit})", min=lo, max=hi, step=step,
                                               initial_value=round((lo + hi) / 2, 3))
        self.c_is_g = gui.add_checkbox("c = g (clearance follows the gap)", initial_value=True)
        self.sliders["clearance_mm"].disabled = True
        self.info = gui.add_markdown("")
        self.export_fmt = gui.add_dropdown("Export format", ("stl", "3mf", "glb"), initial_value="stl")
        self.export_btn = gui.add_button("Export solid")
        if not self.available:
            self.info.content = "The CCM geometry module is not available in this build."
            for h in (self.preset, self.kind, self.export_btn, *self.sliders.values()):
                h.disabled = True
        self.node = ctx.scene.add_frame("/ccm", show_axes=True, axes_length=0.01, axes_radius=0.0004)
        self.mesh_handle = None
        self.mesh_version = 0
        self.last_view: bridge.SolidView | None = None
        self.last_error: str | None = None
        self.last_sent_s = 0.0
        self._req = None
        self._req_s = 0.0
        self._cv = threading.Condition()
        self._stop = False
        self._worker = threading.Thread(target=self._work, name="designer-build", daemon=True)
        self._worker.start()
        self.preset.on_update(self._on_preset)
        self.kind.on_update(self._on_change)
        for s in self.sliders.values():
            s.on_update(self._on_change)
        self.c_is_g.on_update(self._on_change)
        self.export_btn.on_click(self._on_export)
        ctx.on_session(self._on_session)

    # ------------------------------------------------------------------ session
    def _on_session(self, session, changed: frozenset) -> None:
        if "design" in changed:
            self.load(session)

    def load(self, session) -> None:
        """Show the session's design in the controls and build its solid (inside ``programmatic``)."""
        if not self.available or session.design is None:
            return
        kind, values = bridge.design_to_ui(session.design)
        self.kind.value = kind
        for key, v in values.items():
            s = self.sliders[key]
            s.value = min(s.max, max(s.min, round(v / s.step) * s.step)) if key != "theta_a_deg" or kind == "fscm" \
                else s.value
        self.c_is_g.value = abs(values["clearance_mm"] - values["gap_mm"]) < 1e-9
        self.sliders["clearance_mm"].disabled = bool(self.c_is_g.value)
        p = session.presets.get("design")
        self.preset.value = p if p in self.preset.options else "custom"
        self.sliders["theta_a_deg"].disabled = kind != "fscm"
        self.request(bridge.ccm_module().CCMDesign.from_dict(session.design))

    def set_visible(self, visible: bool) -> None:
        self.node.visible = visible

    # ------------------------------------------------------------------ events
    def values(self) -> dict[str, float]:
        v = {k: float(s.value) for k, s in self.sliders.items()}
        if self.c_is_g.value:
            v["clearance_mm"] = v["gap_mm"]
        return v

    def _on_preset(self, _) -> None:
        if self.ctx.applying or self.preset.value == "custom":
            return
        self.ctx.show_view("CCM")
        d = bridge.design_preset_dict(self.preset.value)
        kind, values = bridge.design_to_ui(d)
        with self.ctx.programmatic():
            self.kind.value = kind
            for key, v in values.items():
                if key == "theta_a_deg" and kind != "fscm":
                    continue
                s = self.sliders[key]
                s.value = min(s.max, max(s.min, v))
            self.sliders["theta_a_deg"].disabled = kind != "fscm"
            self.c_is_g.value = abs(values["clearance_mm"] - values["gap_mm"]) < 1e-9
            self.sliders["clearance_mm"].disabled = bool(self.c_is_g.value)
        self.ctx.change(design=d, presets={**self.ctx.session.presets, "design": self.preset.value})
        self.request(bridge.ccm_module().CCMDesign.from_dict(d))

    def _on_change(self, _) -> None:
        if self.ctx.applying:
            return
        self.ctx.show_view("CCM")
        self.sliders["theta_a_deg"].disabled = self.kind.value != "fscm"
        self.sliders["clearance_mm"].disabled = bool(self.c_is_g.value)
        try:
            design = bridge.design_from_ui(self.kind.value, self.values())
        except ValueError as e:
            self._show_invalid(str(e))
            return
        self.ctx.change(design=design.to_dict(), presets={**self.ctx.session.presets, "design": None})
        if self.preset.value != "custom":
            with self.ctx.programmatic():
                self.preset.value = "custom"
        self.request(design)

    def request(self, design) -> None:
        """Ask the build thread for ``design`` (only the latest request is built)."""
        with self._cv:
            self._req = design
            self._req_s = time.perf_counter()
            self._cv.notify()

    def _work(self) -> None:
        while True:
            with self._cv:
                while self._req is None and not self._stop:
                    self._cv.wait()
                if self._stop:
                    return
                design, t0 = self._req, self._req_s
                self._req = None
            try:
                view = bridge.build_view(design)
                if self._stop:
                    return
            except ValueError as e:
                self._show_invalid(str(e))
                continue
            except Exception as e:  # a geometry bug must not stop the designer
                self._show_invalid(f"the solid could not be built ({type(e).__name__}: {e})")
                continue
            self._show(view, t0)

    def _show(self, view: bridge.SolidView, t0: float) -> None:
        self.mesh_handle = self.ctx.scene.add_mesh_simple(
            SOLID_NODE, view.vertices_m, view.faces, color=(230, 200, 120), flat_shading=True, side="double")
        self.ctx.server.flush()
        self.last_view = view
        self.last_error = None
        self.mesh_version += 1
        self.last_sent_s = time.perf_counter() - t0
        ok = "valid, watertight" if view.watertight else "**not watertight**"
        comp = "" if view.components == 1 else f", {view.components} separate bodies"
        self.info.content = (f"**Length** {view.length_m * 1e3:.2f} mm · **mass** {view.mass_kg * 1e3:.2f} g "
                             f"(Delrin) · volume {view.volume_m3 * 1e9:.0f} mm³  \n{ok}{comp} · "
                             f"{len(view.faces)} triangles · build {self.last_sent_s * 1e3:.0f} ms")

    def _show_invalid(self, reason: str) -> None:
        self.last_error = reason
        if self.mesh_handle is not None:
            self.mesh_handle.remove()
            self.mesh_handle = None
        self.mesh_version += 1
        self.info.content = f"**Invalid design** — {reason}"

    def _on_export(self, event) -> None:
        fmt = self.export_fmt.value
        try:
            design = bridge.design_from_ui(self.kind.value, self.values())
            stem = (self.ctx.store.current.stem if self.ctx.store.current is not None else "design")
            path = self.ctx.store.folder / "exports" / f"{stem}-ccm.{fmt}"
            path.parent.mkdir(parents=True, exist_ok=True)
            out = bridge.export_design(design, path)
        except (ValueError, OSError) as e:
            self.ctx.notify("Export refused", str(e), color="red", seconds=None)
            return
        data = out.read_bytes()
        client = event.client
        if client is not None:
            client.send_file_download(out.name, data)
        self.ctx.notify("Exported", f"{out.name} ({len(data) / 1024:.0f} kB) saved in {out.parent}", color="green")

    def stop(self) -> None:
        """Stop the build thread (waits for a build in progress)."""
        with self._cv:
            self._stop = True
            self._cv.notify()
        self._worker.join(10.0)
