"""The wing in the 3D scene (node ``/wing``), drawn the same way at rest (Wing tab) and in a DSNM
run (DSNM tab, Study selections): the body as a tube, every spar link as a tube of the spar's
real diameter, the membrane between LES, DS and body following the links, each CJ as its CCM
solid (when the session knows the design it came from) or as a labelled joint, the mirrored
left wing, the tip trails of the steady cycle and the stroke envelope swept by the LES (its
lines at 13 frames of the steady cycle), and a colour bar for the quantity shown.

Speed: geometry is sent once per run. Each frame sends the instance positions and orientations
of ONE batched mesh holding every link tube of both wings (a unit tube, instance-scaled to the
link's radius and length; coloured per instance), the membrane's few vertices
(2 × 2 × MEMBRANE_POINTS) and the CJ frames' poses, inside one ``server.atomic()``. A headless,
GPU-less chromium is bound by rasterising the moving scene in software, not by these updates
(docs/decisions.md, "Wing playback, instanced meshes").

Frame: body frame of SPEC §1 (x forward, y to the right tip, z down), metres; the left wing
is the mirror image through the x–z plane (y → −y).
"""
from __future__ import annotations

import threading
from typing import Optional

import numpy as np

from . import meshes

BODY_LENGTH_M = 0.24          # drawn fuselage (the body is a point mass in the models)
BODY_DIAMETER_M = 0.045
SHOULDER_RADIUS_M = 0.004
MEMBRANE_RGB = (120, 170, 220)
JOINT_RGB = (230, 80, 60)
CCM_RGB = (230, 200, 120)
ENVELOPE_FRAMES = 7           # LES positions of one stroke, evenly spaced in tip height: the stroke envelope
#: what the wing is coloured by: the trails by the CJ 1 angle or the tip deviation; "stress" colours
#: the CJ solids by the peak von Mises of their design's FE result (offered where one is known)
COLOR_QUANTITIES = ("joint angle", "tip deviation", "stress")
CAMERA_PRESETS = ("3/4", "front", "top", "side", "follow tip")
LEGEND_STEPS = 12
#: shadows off: a shadow pass per light costs a software-rendered browser most of its frame
NO_SHADOW = {"cast_shadow": False, "receive_shadow": False}


def _rot(q: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotation matrices of unit quaternions (..., 4) wxyz."""
    w, x, y, z = np.moveaxis(np.asarray(q, float), -1, 0)
    return np.stack([np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
                     np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
                     np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1)], -2)


def envelope_frames(tip_z_m: np.ndarray, n: int) -> np.ndarray:
    """Indices (into ``tip_z_m``, one steady cycle of the tip's height [m]) of ``n`` frames of one stroke,
    from the highest tip to the lowest, each the first frame after the highest whose height passes one of
    ``n`` evenly spaced levels: drawn as LES lines they outline the swept surface once, evenly, instead
    of twice (down- and upstroke) and bunched at the stroke ends as frames evenly spaced in time are."""
    z = np.asarray(tip_z_m, float)
    if len(z) < 2 or n < 2:
        return np.arange(min(len(z), 1))
    a = int(np.argmax(z))
    zz = np.r_[z[a:], z[:a]]                          # from the top, once round the cycle
    b = int(np.argmin(zz))
    seg = zz[:b + 1]                                  # the top → bottom stroke
    levels = np.linspace(seg[0], seg[-1], n)
    k = [int(np.argmax(seg <= lv + 1e-15)) for lv in levels[:-1]] + [b]
    return np.unique((np.array(k) + a) % len(z))


class WingView:
    """Owns ``/wing``. ``anim`` is what is drawn (a run, or the layout at rest as one frame);
    ``running`` says which. ``stats`` counts what went to the scene (tests and benchmark read it)."""

    def __init__(self, scene) -> None:
        self.scene = scene
        self.node = scene.add_frame("/wing", show_axes=False)
        self.layout = None
        self.anim = None
        self.running = False
        self.frame = 0
        self.follow_tip = False
        self.color_by = COLOR_QUANTITIES[0]
        self.legend: Optional[dict] = None
        self.cj_kinds: list[str] = []        # per drawn CJ: "ccm" (its solid) or "joint" (labelled box)
        self.cj_colors: list[tuple] = []     # per drawn CJ (right wing): the colour it is drawn in
        self.stress: dict = {}               # {placement: peak von Mises Pa} of the CJs with an FE result
        self.stats = {"geometry_sends": 0, "frames": 0}
        self._rest = None                    # (anim, layout, solids) of the layout at rest
        self._handles: list = []
        self._cj_frames: list = []           # (handle, side, mark index)
        self.tubes = None                    # one batched mesh: every link tube of both wings
        self.tube_local: list = []           # per link: its tube's vertices in the link frame
        self.tube_instances: dict = {}       # (side, link) → instance index in ``tubes``
        self._membrane = None
        self._label = None
        self._cj_solid_handles: list = []
        self._lock = threading.RLock()
        self._unit_tube = meshes.tube_y(0.0, 1.0, 1.0, sharp_caps=True)

    def set_visible(self, visible: bool) -> None:
        self.node.visible = visible

    # ------------------------------------------------------------------ what is shown
    def show_layout(self, layout, solids: Optional[dict] = None, stress: Optional[dict] = None) -> None:
        """The layout at driver angle 0 (kept as the picture to return to when a run is cleared);
        ``stress`` {placement: peak von Mises Pa} of the CJs whose FE result is known."""
        from ..bridges.dsnm import rest_animation
        if stress is not None:
            self.stress = dict(stress)
        self._rest = (rest_animation(layout), layout, solids or {})
        if not self.running:
            self._build(*self._rest, running=False)

    def show_animation(self, anim, layout=None, solids: Optional[dict] = None, stress: Optional[dict] = None) -> None:
        """A DSNM run (bridges.dsnm.Animation) of ``layout``; ``solids`` {placement: (V, F)} CCM meshes,
        ``stress`` as in :meth:`show_layout`."""
        if stress is not None:
            self.stress = dict(stress)
        self._build(anim, layout if layout is not None else (self._rest[1] if self._rest else None),
                    solids if solids is not None else (self._rest[2] if self._rest else {}), running=True)

    def clear_animation(self) -> None:
        with self._lock:
            self.running = False
            if self._rest is not None:
                self._build(*self._rest, running=False)
            else:
                self._clear()

    # ------------------------------------------------------------------ building
    def _clear(self) -> None:
        for h in self._handles:
            try:
                h.remove()
            except Exception:  # already gone with its parent
                pass
        self._handles, self._cj_frames, self._cj_solid_handles = [], [], []
        self.tubes, self.tube_instances = None, {}
        self._membrane = self._label = None
        self.cj_kinds, self.cj_colors = [], []
        self.legend = None
        self.anim = None

    def _add(self, h, child: bool = False):
        """Keep ``h`` to remove on the next build (children go with their parent frame)."""
        if not child:
            self._handles.append(h)
        return h

    def _build(self, anim, layout, solids: dict, running: bool) -> None:
        with self._lock:
            self._clear()
            self.anim, self.layout, self.running = anim, layout, running
            self._last_solids = solids
            sc = self.scene
            F, L = anim.pos_m.shape[:2]
            R = _rot(anim.wxyz)                                      # (F, L, 3, 3)
            seg = np.asarray(anim.link_segments_m, float)            # (L, 2, 3), y along the spar
            spar = list(anim.link_spar) or ["les"] * L
            radius = np.array([self._radius(layout, s) for s in spar])
            bench = layout is not None and layout.kind == "benchtop"
            # tubes: ONE batched (instanced) mesh of a unit tube, one instance per link and wing side (the
            # rig: the right wing only), scaled (radius, length, radius) and posed every frame by its
            # instance arrays (an instance-buffer update in the tab, no geometry message)
            self._build_tubes(anim, R, seg, radius, ("r",) if bench else ("r", "l"))
            if bench:                        # the rig: a clamp block at the wing root on a post to the floor
                wr = np.array(layout.wing_root)
                self._add(sc.add_box("/wing/rig/clamp", dimensions=(0.04, 0.03, 0.04), color=(200, 120, 60),
                                     position=tuple(wr), **NO_SHADOW))
                post = 0.05 - wr[2]
                self._add(sc.add_box("/wing/rig/post", dimensions=(0.02, 0.02, post), color=(120, 120, 130),
                                     position=(wr[0], wr[1] - 0.02, wr[2] + post / 2), **NO_SHADOW))
            else:
                bv, bf = meshes.tube_x(-BODY_LENGTH_M / 2, BODY_LENGTH_M / 2, BODY_DIAMETER_M / 2)
                self._add(sc.add_mesh_simple("/wing/body", bv, bf, color=(150, 150, 160), **NO_SHADOW))
            if layout is not None and not bench:    # shoulders: body side → wing root (both sides)
                for side, m in (("r", 1.0), ("l", -1.0)):
                    wr = np.array(layout.wing_root) * (1, m, 1)
                    a = np.array([wr[0], m * BODY_DIAMETER_M / 2 * 0.8, wr[2]])
                    sv, sf = meshes.tube_y(0.0, float(np.linalg.norm(wr - a)), SHOULDER_RADIUS_M)
                    self._add(sc.add_mesh_simple(f"/wing/shoulder_{side}", sv, sf, color=(90, 90, 90),
                                                 position=tuple(a), wxyz=meshes.quat_y_to(wr - a), **NO_SHADOW))
            self._build_membrane(anim)
            self._build_cjs(anim, layout, solids, R)
            self._build_trails(anim)
            if self.color_by == "stress":
                self._draw_legend(self._stress_legend())
            self._label = self._add(sc.add_label("/wing/phase", "", position=tuple(anim.label_pos_m))) \
                if running else None
            if bench:                        # one spar on the rig: no mirrored wing
                import re
                for h in self._handles:
                    if re.match(r"^/wing/(cj\d+l|trail_l|envelope_l)", h.name):
                        h.visible = False
            self._posed = [j for j, fr in enumerate(self._cj_frames) if not (bench and j % 2 == 1)]
            self.stats["geometry_sends"] += 1
            self.apply_frame(anim.loop_start if running else 0)

    def _build_tubes(self, anim, R: np.ndarray, seg: np.ndarray, radius: np.ndarray, sides: tuple) -> None:
        """The link tubes as one batched mesh of a unit tube with sharp caps (its normals radial on
        the side, so the instance scale keeps them so): instance ``tube_instances[(side, k)]`` is link k's tube
        (y from its segment's start to end in the link frame, the spar's radius) in the pose of frame i:
        position ``_tube_pos[i, j]``, orientation ``_tube_wxyz[i, j]``, per-axis scale (r, length, r).
        The left wing's instance is the mirror image M (R v + p), M = diag(1, −1, 1): since the unit tube is
        symmetric under x → −x (Mx), M R v = (M R Mx)(Mx v) draws it with the proper rotation M R Mx, whose
        quaternion is (z, y, x, w) of R's (w, x, y, z), outward winding kept."""
        F, L = anim.pos_m.shape[:2]
        uv, uf = self._unit_tube
        inst = [(side, k) for side in sides for k in range(L)]
        N = len(inst)
        self._tube_pos = np.zeros((F, N, 3), np.float32)
        self._tube_wxyz = np.zeros((F, N, 4), np.float32)
        scales = np.zeros((N, 3), np.float32)
        colors = np.zeros((N, 3), np.uint8)
        span = [sorted((float(seg[k, 0, 1]), float(seg[k, 1, 1]))) for k in range(L)]   # (lo, hi) in y
        self.tube_local = [uv * (radius[k], hi - lo, radius[k]) + (0.0, lo, 0.0) for k, (lo, hi) in enumerate(span)]
        self.tube_instances = {}
        for j, (side, k) in enumerate(inst):
            lo, hi = span[k]
            p = anim.pos_m[:, k] + R[:, k, :, 1] * lo                 # the tube's start: R (0, lo, 0) + p
            q = np.asarray(anim.wxyz[:, k], float)
            if side == "l":
                p = p * (1, -1, 1)
                q = q[:, [3, 2, 1, 0]]
            self._tube_pos[:, j], self._tube_wxyz[:, j] = p, q
            scales[j] = (radius[k], hi - lo, radius[k])
            colors[j] = meshes.instance_rgb(anim.link_colors[k])     # shown as the link colour (sRGB)
            self.tube_instances[(side, k)] = j
        self.tubes = self._add(self.scene.add_batched_meshes_simple(
            "/wing/tubes", uv, uf, batched_wxyzs=self._tube_wxyz[0], batched_positions=self._tube_pos[0],
            batched_scales=scales, batched_colors=colors, lod="off", **NO_SHADOW))

    def drawn_tube(self, side: str, k: int) -> np.ndarray:
        """World vertices (V, 3) [m] of link k's tube on ``side`` ("r"/"l") as the scene holds them now
        (the unit tube under the batched mesh's instance scale, orientation and position)."""
        j = self.tube_instances[(side, k)]
        h = self.tubes
        v = self._unit_tube[0] * np.asarray(h.batched_scales)[j]
        return v @ _rot(np.asarray(h.batched_wxyzs)[j]).T + np.asarray(h.batched_positions)[j]

    @staticmethod
    def _radius(layout, spar: str) -> float:
        if layout is None:
            return 0.002
        sp = layout.les if spar == "les" or layout.ds is None else layout.ds
        return float(sp.diameter_m) / 2

    def _build_membrane(self, anim) -> None:
        if anim.les_edge_m is None or anim.ds_edge_m is None:
            self._membrane_v = None
            return
        a, b = np.asarray(anim.les_edge_m, float), np.asarray(anim.ds_edge_m, float)   # (F, N, 3)
        n = a.shape[1]
        right = np.concatenate([a, b], axis=1)                                           # (F, 2N, 3)
        left = right * (1, -1, 1)
        self._membrane_v = np.concatenate([right, left], axis=1).astype(np.float32)      # (F, 4N, 3)
        f = meshes.strip_faces(n)
        faces = np.vstack([f, f[:, ::-1] + 2 * n])
        self._membrane = self._add(self.scene.add_mesh_simple(
            "/wing/membrane", self._membrane_v[0], faces, color=MEMBRANE_RGB, opacity=0.55, side="double",
            flat_shading=False, **NO_SHADOW))

    def _build_cjs(self, anim, layout, solids: dict, R: np.ndarray) -> None:
        sc = self.scene
        marks = list(anim.cj_marks)
        F = anim.pos_m.shape[0]
        self._cj_pos = np.zeros((F, 2 * len(marks), 3), np.float32)
        self._cj_wxyz = np.zeros((F, 2 * len(marks), 4), np.float32)
        for m, (k, off) in enumerate(marks):
            p = anim.pos_m[:, k] + np.einsum("fij,j->fi", R[:, k], np.asarray(off, float))
            q = anim.wxyz[:, k]
            mp, mq = meshes.mirror_pose(p, q)
            self._cj_pos[:, 2 * m], self._cj_wxyz[:, 2 * m] = p, q
            self._cj_pos[:, 2 * m + 1], self._cj_wxyz[:, 2 * m + 1] = mp, mq
            pi = anim.cj_placements[m] if m < len(anim.cj_placements) else None
            pl = layout.placements[pi] if (layout is not None and pi is not None) else None
            solid = solids.get(pi) if pi is not None else None
            kind = "ccm" if solid is not None else "joint"
            self.cj_kinds.append(kind)
            col = CCM_RGB if solid is not None else JOINT_RGB
            if self.color_by == "stress" and pi in self.stress:
                col = tuple(int(c) for c in meshes.stress_colors([self.stress[pi]], meshes.YIELD_CUTOFF_PA)[0])
            self.cj_colors.append(col)
            for s, side in enumerate(("r", "l")):
                fr = self._add(sc.add_frame(f"/wing/cj{m}{side}", show_axes=False,
                                            position=tuple(self._cj_pos[0, 2 * m + s]),
                                            wxyz=tuple(self._cj_wxyz[0, 2 * m + s])))
                self._cj_frames.append(fr)
                if solid is not None:
                    v, f = np.asarray(solid[0], np.float32), np.asarray(solid[1], np.uint32)
                    v = v - (0.0, float(v[:, 1].min() + v[:, 1].max()) / 2, 0.0)      # centred on the joint
                    if side == "l":
                        v, f = meshes.mirror_y(v, f)
                    self._cj_solid_handles.append(self._add(sc.add_mesh_simple(
                        f"{fr.name}/ccm", v, f, color=col, flat_shading=True, side="double", **NO_SHADOW), True))
                else:
                    length = max(pl.cj.length_m if pl is not None else 0.02, 0.01)
                    self._cj_solid_handles.append(self._add(sc.add_box(
                        f"{fr.name}/joint", dimensions=(0.0127, length, 0.0127), color=col, **NO_SHADOW), True))
                    if side == "r":
                        name = (pl.cj.name or "CJ") if pl is not None else "CJ"
                        self._add(sc.add_label(f"{fr.name}/label", f"CJ {m + 1}: {name}",
                                               position=(0.0, 0.0, -0.02)), True)

    def _build_trails(self, anim) -> None:
        """Tip trails of the steady cycle (coloured by ``color_by``) and the stroke envelope."""
        sc = self.scene
        lo, hi = anim.loop_start, anim.loop_end
        if anim.tip_m is None or hi <= lo:
            return
        tip = np.asarray(anim.tip_m[lo:hi + 1], float)
        if self.color_by == "stress":       # the CJs carry the colour; the trails are plain
            legend, cols = {}, np.tile(np.array([[90, 90, 110]], np.uint8), (len(tip), 1))
        else:
            u, legend = self._trail_values(anim)
            cols = meshes.colormap(u)
        for side, m in (("r", 1.0), ("l", -1.0)):
            pts = tip * (1, m, 1)
            segs = np.stack([pts[:-1], pts[1:]], axis=1).astype(np.float32)
            c = np.stack([cols[:-1], cols[1:]], axis=1)
            self._add(sc.add_line_segments(f"/wing/trail_{side}", segs, colors=c, line_width=3.0))
        # stroke envelope: the LES at evenly spaced heights of one stroke (top → bottom of the steady cycle)
        idx = envelope_frames(tip[:, 2], ENVELOPE_FRAMES) + lo
        L = anim.pos_m.shape[1]
        les = [k for k in range(L) if (anim.link_spar or ["les"] * L)[k] == "les"]
        les.sort(key=lambda k: anim.link_segments_m[k][0][1] + 0.0)
        Ri = _rot(anim.wxyz[idx][:, les])                                    # (E, nl, 3, 3)
        ends = anim.pos_m[idx][:, les] + np.einsum("elij,lj->eli", Ri, np.asarray(anim.link_segments_m)[les, 0])
        R = _rot(anim.wxyz[idx][:, les[-1]])
        tipe = anim.pos_m[idx][:, les[-1]] + np.einsum("fij,j->fi", R, anim.link_segments_m[les[-1]][1])
        poly = np.concatenate([ends, tipe[:, None]], axis=1)                # (E, nl+1, 3)
        # drawn as the LES lines of the sampled frames: with the translucent surface a GPU-less
        # chromium drew the paused wing at 0.8–1 frames/s, 3.3 without it (docs/decisions.md)
        segs = np.stack([poly[:, :-1], poly[:, 1:]], axis=2).reshape(-1, 2, 3)
        for side, m in (("r", 1.0), ("l", -1.0)):
            self._add(sc.add_line_segments(f"/wing/envelope_{side}", (segs * (1, m, 1)).astype(np.float32),
                                           colors=(200, 200, 222), line_width=1.0))
        self._draw_legend(legend)

    def _stress_legend(self) -> dict:
        """The legend of colour "stress": the FE stress scale from 0 to the 45 MPa cutoff (empty when
        no drawn CJ has an FE result)."""
        known = [p for p in self.stress if p in set(getattr(self.anim, "cj_placements", ()) or ())]
        if not known:
            return {}
        return {"quantity": "CJ peak von Mises (FE)", "unit": "MPa", "low": 0.0,
                "high": meshes.YIELD_CUTOFF_PA / 1e6, "scale": "stress",
                "values": {p: self.stress[p] / 1e6 for p in known}}

    def _trail_values(self, anim) -> tuple[np.ndarray, dict]:
        """(values in [0, 1] along the steady cycle, legend) of the colour quantity."""
        lo, hi = anim.loop_start, anim.loop_end
        if self.color_by == "joint angle" and anim.cj_angle_deg is not None and anim.cj_angle_deg.shape[1]:
            vals, name, unit = anim.cj_angle_deg[lo:hi + 1, 0], "CJ 1 bending angle φ", "°"
        else:
            x = anim.tip_series.get("x tip−root") if anim.tip_series else None
            if x is None:
                return np.full(hi - lo + 1, 0.5), {}
            vals, name, unit = np.asarray(x, float), "tip deviation x tip − x root", "% R"
        vmin, vmax = float(np.min(vals)), float(np.max(vals))
        u = (vals - vmin) / (vmax - vmin) if vmax > vmin else np.full(len(vals), 0.5)
        return u, {"quantity": name, "unit": unit, "low": vmin, "high": vmax}

    def _draw_legend(self, legend: dict) -> None:
        """A colour bar beside the right wing tip: LEGEND_STEPS viridis boxes, low (bottom) to high."""
        if not legend:
            self.legend = None
            return
        sc = self.scene
        h = 0.2 / LEGEND_STEPS
        x0, y0 = -0.3, 0.62
        stress = legend.get("scale") == "stress"

        def color(u: float) -> tuple:
            if stress:
                return tuple(int(v) for v in meshes.stress_colors([u * legend["high"]], legend["high"])[0])
            return tuple(int(v) for v in meshes.colormap(u))
        for k in range(LEGEND_STEPS):
            c = color((k + 0.5) / LEGEND_STEPS)
            self._add(sc.add_box(f"/wing/legend/b{k}", dimensions=(0.012, 0.012, h), color=c,
                                 position=(x0, y0, -(k + 0.5) * h), **NO_SHADOW))
        self._add(sc.add_label("/wing/legend/name", f"{'CJ' if stress else 'trail'} colour: {legend['quantity']} "
                                                    f"({legend['unit']})",
                               position=(x0, y0, -0.2 - 0.08)))   # clear of the "high" value
        self._add(sc.add_label("/wing/legend/high", f"{legend['high']:.3g}", position=(x0, y0 + 0.015, -0.2)))
        self._add(sc.add_label("/wing/legend/low", f"{legend['low']:.3g}", position=(x0, y0 + 0.015, 0.0)))
        self.legend = {**legend, "bottom_color": color(0.0), "top_color": color(1.0)}

    def set_color_by(self, quantity: str) -> None:
        """Colour the trails by ``quantity`` (one of COLOR_QUANTITIES) and redraw them."""
        if quantity not in COLOR_QUANTITIES:
            raise ValueError(f"colour quantity = {quantity!r} is not one of {COLOR_QUANTITIES}")
        self.color_by = quantity
        with self._lock:
            if self.anim is not None:
                frame = self.frame
                self._build(self.anim, self.layout, self._solids_now(), self.running)
                self.apply_frame(frame)

    def _solids_now(self) -> dict:
        return getattr(self, "_last_solids", {})

    # ------------------------------------------------------------------ playback
    def apply_frame(self, i: int, server=None) -> Optional[int]:
        """Pose the wing at frame ``i`` (clamped): one batched tube update, the CJ frames and the
        membrane vertices, in one websocket batch when ``server`` is given; returns the frame."""
        anim = self.anim
        if anim is None:
            return None
        i = int(min(max(i, 0), len(anim.t_s) - 1))
        with self._lock:
            ctx = server.atomic() if server is not None else _Null()
            with ctx:
                if self.tubes is not None:
                    self.tubes.batched_positions = self._tube_pos[i]
                    self.tubes.batched_wxyzs = self._tube_wxyz[i]
                for j in self._posed:               # the hidden left wing of the rig is not posed
                    fr = self._cj_frames[j]
                    fr.position = self._cj_pos[i, j]
                    fr.wxyz = self._cj_wxyz[i, j]
                if self._membrane is not None:
                    self._membrane.vertices = self._membrane_v[i]
                if self._label is not None and self._label.text != f"phase {anim.phase[i]}":
                    self._label.text = f"phase {anim.phase[i]}"
                if self.follow_tip and server is not None and anim.tip_m is not None:
                    tip = np.asarray(anim.tip_m[i], float)
                    for c in list(server.get_clients().values()):
                        try:
                            c.camera.look_at = tuple(tip)
                            c.camera.position = tuple(tip + (0.35, -0.25, -0.25))
                        except Exception:  # a tab that left
                            pass
        self.frame = i
        self.stats["frames"] += 1
        return i

    # ------------------------------------------------------------------ cameras
    def camera(self, preset: str) -> tuple[tuple, tuple]:
        """(position, look_at) of a camera preset (3/4: ahead, left, above, aimed left of the body; front: from ahead, +x; top: from above, −z;
        side: from the right, +y) framing both wings; "follow tip" starts at the right tip."""
        span = 0.55 if self.layout is None else float(self.layout.half_span_m) + 0.05
        c = np.array([0.0, 0.0, 0.0])
        if preset == "3/4":          # aimed at the left wing so both wings clear the GUI panel on the right
            c = np.array([0.0, -0.22 * span / 0.55, 0.0])
            pos = tuple(c + np.array([0.45, -0.42, -0.45]) * span / 0.55)   # ~0.8 m away: the wing fills the view
        elif preset == "front":
            pos = (1.6 * span, 0.0, -0.3)
        elif preset == "top":
            pos = (0.05, 0.0, -2.2 * span)
        elif preset == "side":
            pos = (0.0, 2.0 * span, -0.15)
            c = np.array([0.0, 0.3 * span, 0.0])
        elif preset == "follow tip":
            tip = np.asarray(self.anim.tip_m[self.frame] if self.anim is not None and self.anim.tip_m is not None
                             else (0.1, span, 0.0), float)
            return tuple(float(v) for v in tip + (0.35, -0.25, -0.25)), tuple(float(v) for v in tip)
        else:
            raise ValueError(f"camera preset = {preset!r} is not one of {CAMERA_PRESETS}")
        return tuple(float(v) for v in pos), tuple(float(v) for v in c)


class _Null:
    def __enter__(self):
        return self

    def __exit__(self, *a):
        return False
