"""Study tab and APOF browser (issue 10).

Study: load a study file (``sessions/*.study.json``) or edit one in the GUI (family,
variables and bounds, objectives with cutoffs, budget, workers or a Dask address);
run, pause, resume and cancel it as a background job process. A study job belongs
to the server, not to a browser tab: closing the tab does not stop it and every new
tab shows it (all GUI state lives on the server). Pause kills the job process; the
archive and checkpoint written every generation stay and Resume continues from them
(``solvers.optimize.Study.run(resume=True)``). A monitor thread reads the archive twice
a second: generation, evaluations, cache hits (duplicates), spread, hypervolume.

APOF browser: the aggregated Pareto-optimal front (``solvers.insight.apof``) as
clickable spheres in the scene (view "Front"; axes and colour/size chosen from the
objectives), 2D plotly projections of every objective pair, filters as in Tables
2.3/4.4 (``solvers.insight.funnel``) with counts. Selecting a point (click a sphere
or pick its id) shows its inputs and outputs and loads it: a CCM design into the
Designer (its solid), a DSNM design into the Wing and its kinematics animating in
the DSNM tab (a cached trajectory per design under results/ is reused).
"""
from __future__ import annotations

import json
import math
import threading
from pathlib import Path
from typing import TYPE_CHECKING, Optional

import numpy as np

from .. import actions, bridge
from ..jobs import JobRunner
from ..session import SESSION_FIELDS

if TYPE_CHECKING:  # pragma: no cover
    from ..app import PanelContext
    from ..jobs import Job

POLL_S = 0.5
FRONT_BOX_M = 0.3     # the front is drawn in a 0.3 m cube of the scene (objective axes scaled to it)
LEGEND_STEPS = 16     # boxes of the scene's colour bar


def _num_or_none(text: str, field: str) -> Optional[float]:
    t = (text or "").strip()
    if not t:
        return None
    try:
        v = float(t)
    except ValueError:
        raise ValueError(f"{field} = {t!r} is not a number (leave it empty for no limit)") from None
    if not math.isfinite(v):
        raise ValueError(f"{field} = {t!r} must be finite")
    return v


ROLES = ("off", "objective", "penalty")
SENSES = ("minimise", "maximise")      # duality 1, −1


def _num(text: str, field: str) -> float:
    v = _num_or_none(text, field)
    if v is None:
        raise ValueError(f"{field} is empty; type a number")
    return v


def _default_bounds() -> dict:
    """Bounds (deg, mm) of the CCM variables from geometry.ccm.BOUNDS_DEG_MM (SPEC §3)."""
    m = bridge.ccm_module()
    b = getattr(m, "BOUNDS_DEG_MM", {}) if m is not None else {}
    names = {"phi_c": "phi_c_deg", "phi_j": "phi_j_deg", "theta_a": "theta_a_deg", "rc": "rc_mm", "rt": "rt_mm",
             "gap": "gap_mm", "clearance": "clearance_mm"}
    return {names[k]: (float(v[0]), float(v[1])) for k, v in b.items() if k in names}


def _viridis(u: float) -> tuple[int, int, int]:
    stops = np.array([(68, 1, 84), (59, 82, 139), (33, 145, 140), (94, 201, 98), (253, 231, 37)], float)
    u = min(1.0, max(0.0, float(u))) * (len(stops) - 1)
    i = min(int(u), len(stops) - 2)
    c = stops[i] + (u - i) * (stops[i + 1] - stops[i])
    return tuple(int(round(x)) for x in c)


class StudyPanel:
    """Study controls, the study job and the APOF browser (scene nodes under ``/front``)."""

    def __init__(self, ctx: "PanelContext") -> None:
        self.ctx = ctx
        gui = ctx.gui
        self.available = bridge.optimize_module() is not None
        self.runner = JobRunner(max_workers=1, on_update=self._on_job)   # studies do not queue behind DSNM runs
        self.job: Optional["Job"] = None
        self.dsnm_job: Optional["Job"] = None     # the DSNM run of a selected design
        self.paused = False
        self.cancelled = False
        self.doc: Optional[dict] = None          # the study file dict being edited / run
        self.study_path: Optional[Path] = None
        self.spec = None
        self.state: Optional[bridge.StudyState] = None
        self.front: list = []                    # APOF records (after filters)
        self.apof_all: list = []
        self.selected_id: Optional[int] = None
        self.selected_record: Optional[dict] = None
        self.loaded_ids: list[int] = []          # designs loaded by a selection (tests read it)
        self._ref_point = None
        self._nodes: dict[int, object] = {}
        self._legend_nodes: list = []
        self.legend: Optional[dict] = None   # the drawn colour bar: objective, low, high, colours (tests read it)
        self._front_key = None
        self._plot = None
        self._lock = threading.RLock()
        self._refresh_lock = threading.RLock()
        self._stop = threading.Event()

        files = bridge.study_files(ctx.store.folder) or ("(none)",)
        self.file = gui.add_dropdown("Study file", files, initial_value=files[0])
        self.load_btn = gui.add_button("Load study file")
        self.info = gui.add_markdown("No study loaded." if self.available else
                                     "The study solver (solvers.optimize) is not available in this build.")
        with gui.add_folder("Build / edit", expand_by_default=False):
            fams = tuple(sorted(bridge.optimize_module().FAMILIES)) if self.available else ("(none)",)
            self.family = gui.add_dropdown("Family", fams, initial_value=fams[0])
            self.study_name = gui.add_text("Study name", initial_value="my")
            self.family_params = gui.add_text("Family parameters (JSON object)", initial_value="{}")
            self.vars_folder = gui.add_folder("Variables and bounds")
            with self.vars_folder:
                self.new_var = gui.add_text("New variable name", initial_value="")
                self.add_var_btn = gui.add_button("Add variable")
            self.outs_folder = gui.add_folder("Objectives and penalties")
            self.cons_folder = gui.add_folder("Constraints")
            with self.cons_folder:
                self.linear = gui.add_text("Linear (one per line: -1*rc_mm + 0.5*rt_mm <= -1)", initial_value="",
                                           multiline=True)
            self.seed = gui.add_number("Seed", initial_value=1, min=0, max=2 ** 31 - 1, step=1)
            self.max_evals = gui.add_text("Max evaluations (empty: no limit)", initial_value="")
            self.stall = gui.add_number("Stall limit (gens)", initial_value=5, min=2, max=10000, step=1)
            self.spread_tol = gui.add_text("Spread tolerance (empty: no convergence rule)", initial_value="0.001")
            self.save_name = gui.add_text("Save study as", initial_value="my.study.json")
            self.save_btn = gui.add_button("Save study file")
        self._var_rows: dict[str, tuple] = {}
        self._out_rows: dict[str, tuple] = {}
        self._nonlin_rows: dict[str, object] = {}
        self.population = gui.add_number("Population", initial_value=40, min=4, max=100000, step=1)
        self.generations = gui.add_number("Generations", initial_value=10, min=0, max=100000, step=1)
        self.workers = gui.add_number("Workers (local processes)", initial_value=1, min=1, max=256, step=1)
        self.dask = gui.add_text("Dask scheduler (tcp://…, empty: local)", initial_value="")
        self.run_btn = gui.add_button("Run study", disabled=True)
        self.pause_btn = gui.add_button("Pause", disabled=True)
        self.resume_btn = gui.add_button("Resume", disabled=True)
        self.cancel_btn = gui.add_button("Cancel study", color="red", disabled=True)
        self.bar = gui.add_progress_bar(0.0, visible=False, animated=True)
        self.live = gui.add_markdown("")
        self.history_folder = gui.add_folder("History (per generation)")
        with gui.add_folder("APOF browser"):
            self.front_md = gui.add_markdown("No front yet.")
            none = ("(none)",)
            self.ax_x = gui.add_dropdown("X axis", none, initial_value="(none)")
            self.ax_y = gui.add_dropdown("Y axis", none, initial_value="(none)")
            self.ax_z = gui.add_dropdown("Z axis", none, initial_value="(none)")
            self.color_by = gui.add_dropdown("Colour by", none, initial_value="(none)")
            self.size_by = gui.add_dropdown("Size by", none, initial_value="(none)")
            self.filters_folder = gui.add_folder("Filters (Tables 2.3/4.4)")
            self.funnel_md = gui.add_markdown("")
            self.point = gui.add_dropdown("Design", none, initial_value="(none)")
            self.selected_md = gui.add_markdown("")
        with gui.add_folder("Trial table (the front's designs)"):
            self.sort_by = gui.add_dropdown("Sort by", ("id",), initial_value="id")
            self.descending = gui.add_checkbox("Descending", initial_value=False)
            self.table_md = gui.add_markdown("")
        self.kin_btn = gui.add_button("Wing kinematics of this design", disabled=True,
                                      hint="an FE study's design: its CJ (FE) in the wing's selected placement, "
                                           "then the wing's DSNM")
        self.kin_md = gui.add_markdown("")
        self.plots_folder = gui.add_folder("Front projections")
        self._filter_boxes: dict[str, tuple] = {}
        self._history_plot = None
        self._history_key = None
        self.history: Optional[dict] = None      # the plotted history (tests read it)
        self.table_ids: list[int] = []           # the trial table's rows, in order (tests read it)

        self.load_btn.on_click(lambda _: self.load_file(self.file.value))
        self.family.on_update(lambda _: None if self.ctx.applying else self._guard(self._on_family))
        self.add_var_btn.on_click(lambda _: self._guard(lambda: self.add_variable(self.new_var.value)))
        self.save_btn.on_click(lambda _: self._guard(lambda: self.save_as(self.save_name.value)))
        self.run_btn.on_click(lambda _: self._guard(lambda: self.run(resume=False)))
        self.resume_btn.on_click(lambda _: self._guard(lambda: self.run(resume=True)))
        self.pause_btn.on_click(lambda _: self.pause())
        self.cancel_btn.on_click(lambda _: self.cancel())
        for d in (self.ax_x, self.ax_y, self.ax_z, self.color_by, self.size_by):
            d.on_update(lambda _: self._draw_front(force=True))
        self.point.on_update(self._on_point)
        self.kin_btn.on_click(lambda _: self.wing_kinematics())
        self.sort_by.on_update(lambda _: self._guard(self._draw_table))
        self.descending.on_update(lambda _: self._guard(self._draw_table))
        self.root = ctx.scene.add_frame("/front", show_axes=False, visible=False)
        ctx.on_session(self._on_session)
        self._thread = threading.Thread(target=self._monitor, name="study-monitor", daemon=True)
        self._thread.start()
        if self.available:
            self._fill_form(self.family.value, bridge.study_template(ctx.store.folder, self.family.value))

    # ------------------------------------------------------------------ helpers
    def _guard(self, fn) -> None:
        try:
            fn()
        except ValueError as e:
            self.info.content = f"**Refused:** {e}"
            self.ctx.notify("Study refused", str(e), color="red", seconds=10.0)

    def set_visible(self, visible: bool) -> None:
        self.root.visible = visible

    def _on_session(self, session, changed: frozenset) -> None:
        if changed == SESSION_FIELDS:
            self.load(session)
            return
        rid = session.ui.get("study_selected")
        if "ui" in changed and rid is not None and rid != self.selected_id and self.state is not None:
            self.select(int(rid))      # a trial picked in another tab (Insight's parallel coordinates)

    def load(self, session) -> None:
        """Sessions do not hold studies (study files do); refresh the list of study files."""
        files = bridge.study_files(self.ctx.store.folder) or ("(none)",)
        self.file.options = files

    # ------------------------------------------------------------------ study file
    def load_file(self, name: str) -> None:
        if name == "(none)":
            return
        from solvers.io import confined_path, read_json
        try:
            path = confined_path(self.ctx.store.folder, name)
            doc = read_json(path)
            self.set_doc(doc, path)
        except ValueError as e:
            self.info.content = f"**The study file could not be read:** {e}"
            return

    def set_doc(self, doc: dict, path: Optional[Path]) -> None:
        spec = bridge.optimize_module().parse_study(doc, where=str(path or "study"))
        with self._lock:
            self.doc, self.study_path, self.spec = doc, path, spec
            self._ref_point = None
            self.state = None
            self._front_key = None
            self.selected_id = None
        self._fill_form(spec.family, doc)
        with self.ctx.programmatic():
            if path is not None:
                self.save_name.value = path.name
        self.info.content = (f"**{spec.name}** — family `{spec.family}`, {len(spec.variables)} variables, "
                             f"{len(spec.objectives)} objectives, archive `{spec.archive}`"
                             + (f"\n\n{doc.get('description')}" if doc.get("description") else ""))
        self._setup_front_controls()
        self._build_filters()
        self.run_btn.disabled = False
        self._update_buttons()
        self.refresh()

    # ------------------------------------------------------------------ the study builder
    def _on_family(self) -> None:
        fam = self.family.value
        self._fill_form(fam, bridge.study_template(self.ctx.store.folder, fam, self.doc))

    def _fill_form(self, family: str, doc: Optional[dict]) -> None:
        """Show ``doc`` (a study file dict, or None: the family's bare form) in the builder's
        controls: one row per variable (use, lower, upper), one per family output (role, sense,
        scaling, cutoff, weight), one checkbox per family constraint."""
        fam = bridge.optimize_module().get_family(family)
        doc = doc or {}
        gui = self.ctx.gui
        for rows in (self._var_rows, self._out_rows):
            for row in rows.values():
                for h in row:
                    h.remove()
            rows.clear()
        for h in self._nonlin_rows.values():
            h.remove()
        self._nonlin_rows.clear()
        with self.ctx.programmatic():
            self.family.value = family
            self.study_name.value = str(doc.get("name", self.study_name.value if not doc else "study"))
            self.family_params.value = json.dumps(doc.get("family_params", {}))
            given = {v["name"]: v for v in doc.get("variables", [])}
            names = list(given) + [n for n in (fam.variables or ()) if n not in given]
            bounds = _default_bounds()
            with self.vars_folder:
                for n in names:
                    v = given.get(n, {})
                    lo, hi = (v["lower"], v["upper"]) if v else bounds.get(n, (0.0, 1.0))
                    self._add_var_row(n, bool(v) or not doc, lo, hi)
            objs = {o["output"]: o for o in doc.get("objectives", [])}
            pens = {p["output"]: p for p in doc.get("penalties", [])}
            outs = list(objs) + [o for o in pens if o not in objs] + [o for o in fam.outputs
                                                                      if o not in objs and o not in pens]
            with self.outs_folder:
                for o in outs:
                    if o in objs:
                        row = objs[o]
                        role = "objective"
                    elif o in pens:
                        row, role = pens[o], "penalty"
                    else:
                        row, role = {}, "off"
                    cut = row.get("cutoff")
                    r = (gui.add_dropdown(f"{o}", ROLES, initial_value=role),
                         gui.add_dropdown(f"{o}: sense", SENSES, initial_value=SENSES[0] if int(row.get("duality", 1)) == 1
                                          else SENSES[1]),
                         gui.add_text(f"{o}: scaling", initial_value=repr(float(row.get("scaling", 1.0)))),
                         gui.add_text(f"{o}: cutoff (empty: none)", initial_value="" if cut is None else repr(float(cut))),
                         gui.add_text(f"{o}: weight", initial_value=repr(float(row.get("weight", 0.0)))))
                    self._out_rows[o] = r
            cons = doc.get("constraints") or {}
            with self.cons_folder:
                given_nl = [c for c in (cons.get("nonlinear") or []) if c in fam.constraints]
                for c in given_nl + [c for c in fam.constraints if c not in given_nl]:
                    self._nonlin_rows[c] = gui.add_checkbox(f"{c} ≤ 0 (family constraint)",
                                                            initial_value=c in (cons.get("nonlinear") or []))
            self.linear.value = bridge.linear_constraints_text(cons.get("linear", []))
            b = doc.get("budget", {})
            self.population.value = int(b.get("population", self.population.value))
            self.generations.value = int(b.get("generations", self.generations.value))
            self.max_evals.value = "" if b.get("max_evaluations") is None else str(int(b["max_evaluations"]))
            self.seed.value = int(doc.get("seed", 1))
            conv = doc.get("convergence", {}) if "convergence" in doc else {}
            self.stall.value = int((conv or {}).get("stall_generations", 5))
            self.spread_tol.value = "" if conv is None else repr(float(conv.get("spread_tolerance", 1e-3)))
            self._template = doc

    def _add_var_row(self, name: str, use: bool, lo: float, hi: float) -> None:
        gui = self.ctx.gui
        self._var_rows[name] = (gui.add_checkbox(f"use {name}", initial_value=use),
                                gui.add_text(f"{name}: lower", initial_value=repr(float(lo))),
                                gui.add_text(f"{name}: upper", initial_value=repr(float(hi))))

    def add_variable(self, name: str) -> None:
        """Add a design variable row (families that accept any names, e.g. zdt1's x1..xn)."""
        n = (name or "").strip()
        if not n.isidentifier():
            raise ValueError(f"variable name = {name!r} must be a name such as x5 or k_phiphi")
        if n in self._var_rows:
            raise ValueError(f"variable {n!r} is already in the study")
        fam = bridge.optimize_module().get_family(self.family.value)
        if fam.variables is not None and n not in fam.variables:
            raise ValueError(f"variable {n!r} is not an input of family {fam.name!r}; allowed: {list(fam.variables)}")
        with self.vars_folder:
            lo, hi = _default_bounds().get(n, (0.0, 1.0))
            self._add_var_row(n, True, lo, hi)

    def form(self) -> dict:
        """The builder's controls as a form dict for ``bridge.study_doc_from_form`` (numbers parsed,
        bad text refused naming the control)."""
        try:
            fp = json.loads(self.family_params.value or "{}")
        except json.JSONDecodeError as e:
            raise ValueError(f"family parameters text is not JSON: {e}") from None
        if not isinstance(fp, dict):
            raise ValueError(f"family parameters = {self.family_params.value!r} must be a JSON object {{...}}")
        variables = [(n, _num(lo.value, f"{n}: lower"), _num(hi.value, f"{n}: upper"))
                     for n, (use, lo, hi) in self._var_rows.items() if use.value]
        objectives, penalties = [], []
        for o, (role, sense, sc, cut, w) in self._out_rows.items():
            if role.value == "objective":
                objectives.append({"output": o, "scaling": _num(sc.value, f"{o}: scaling"),
                                   "duality": 1 if sense.value == SENSES[0] else -1,
                                   "cutoff": _num_or_none(cut.value, f"{o}: cutoff"),
                                   "weight": _num(w.value, f"{o}: weight")})
            elif role.value == "penalty":
                c = _num_or_none(cut.value, f"{o}: cutoff")
                if c is None:
                    raise ValueError(f"{o}: cutoff is empty; a penalty needs the cutoff above which it acts")
                penalties.append({"output": o, "scaling": _num(sc.value, f"{o}: scaling"), "cutoff": c})
        mx = _num_or_none(self.max_evals.value, "max evaluations")
        return {"name": self.study_name.value, "family": self.family.value, "family_params": fp,
                "variables": variables, "objectives": objectives, "penalties": penalties,
                "nonlinear": [c for c, h in self._nonlin_rows.items() if h.value], "linear": self.linear.value,
                "population": int(self.population.value), "generations": int(self.generations.value),
                "max_evaluations": None if mx is None else int(mx), "seed": int(self.seed.value),
                "stall_generations": int(self.stall.value),
                "spread_tolerance": _num_or_none(self.spread_tol.value, "spread tolerance"),
                "archive": (self.doc or {}).get("archive") if (self.doc or {}).get("name") == self.study_name.value
                else None}

    def built_doc(self) -> dict:
        """The study file dict the builder's controls describe, validated (study-file schema)."""
        return bridge.study_doc_from_form(self.form(), getattr(self, "_template", None) or self.doc)

    def _edited_doc(self) -> dict:
        if self.doc is None:
            raise ValueError("load a study file first (or save one from Build / edit)")
        return self.built_doc()

    def save_as(self, name: str) -> Path:
        """Write the edited study to the sessions folder (atomic; the name is confined there). A
        study saved under a new file name gets its own archive (NAME.archive.jsonl), so it never
        continues another study's archive."""
        from solvers.io import atomic_write_json, confined_path
        if not name.endswith(".study.json"):
            raise ValueError(f"study file name = {name!r} must end in .study.json")
        path = confined_path(self.ctx.store.folder, name)
        form = self.form()
        if self.study_path is None or path.resolve() != self.study_path.resolve():
            form["archive"] = path.name[:-len(".study.json")] + ".archive.jsonl"   # a new file: its own archive
        doc = bridge.study_doc_from_form(form, getattr(self, "_template", None) or self.doc)
        atomic_write_json(path, doc)
        self.file.options = bridge.study_files(self.ctx.store.folder)
        self.file.value = path.name
        self.set_doc(doc, path)
        return path

    # ------------------------------------------------------------------ run control
    @property
    def running(self) -> bool:
        return self.job is not None and not self.job.finished

    def _update_buttons(self) -> None:
        r = self.running
        self.run_btn.disabled = r or self.doc is None
        self.pause_btn.disabled = not r
        self.cancel_btn.disabled = not (r or self.paused)
        arch = self.archive_path
        self.resume_btn.disabled = r or arch is None or not arch.with_name(arch.name + ".checkpoint.json").exists()

    @property
    def archive_path(self) -> Optional[Path]:
        if self.spec is None or self.study_path is None:
            return None
        from solvers.io import confined_path
        return confined_path(self.study_path.parent, self.spec.archive)

    def run(self, resume: bool = False) -> "Job":
        """Start (or resume) the study in a job process. The edited study is saved first
        (to its file) so the archive always belongs to the file that made it."""
        if self.running:
            raise ValueError("a study is already running; pause or cancel it first")
        doc = self._edited_doc()
        if self.study_path is None:
            raise ValueError("save the study file first (Build / edit → Save study file)")
        if bridge.optimize_module().parse_study(doc) != self.spec:
            from solvers.io import atomic_write_json
            atomic_write_json(self.study_path, doc)
            self.set_doc(doc, self.study_path)
        arch = self.archive_path
        if not resume and (arch.exists() or arch.with_name(arch.name + ".checkpoint.json").exists()):
            raise ValueError(f"archive {arch.name!r} already exists: press Resume to continue it, or change "
                             f"'archive' in the study file")
        workers = int(self.workers.value)
        dask = self.dask.value.strip() or None
        if dask is not None and not dask.startswith(("tcp://", "tls://", "ws://", "inproc://")):
            raise ValueError(f"Dask scheduler = {dask!r} must be an address such as tcp://host:8786")
        self.paused = self.cancelled = False
        self.live.content = ("Resuming…" if resume else "Starting…")
        self.bar.value = 0.0
        self.bar.visible = True
        self.job = self.runner.submit(bridge.run_study_job, str(self.study_path), resume, workers, dask,
                                      name=f"study {self.spec.name}")
        self._update_buttons()
        self.ctx.notify(f"Study {'resumed' if resume else 'started'}: {self.spec.name}",
                        "it keeps running when this tab is closed", seconds=3.0)
        return self.job

    def pause(self) -> None:
        """Stop the study process; archive and checkpoint stay for Resume."""
        if self.running:
            self.paused = True
            self.job.cancel(wait=True)
        self._update_buttons()

    def cancel(self) -> None:
        """Stop the study for good (its archive stays on disk as a record of what ran)."""
        self.paused = False
        self.cancelled = True
        if self.running:
            self.job.cancel(wait=True)
        self.refresh()
        self._update_buttons()

    def _on_job(self, job: "Job") -> None:
        if job is not self.job:
            return
        self.bar.value = 100.0 * job.fraction
        if job.finished:
            self.bar.visible = False
            self._update_buttons()
            self.refresh()
            if job.state.value == "done":
                self.ctx.notify(f"Study finished: {self.spec.name}", f"stopped by {job.result['stop_reason']}",
                                color="green")
            elif job.state.value == "failed":
                self.live.content += f"\n\n**Study failed:** {job.error}"
                self.ctx.notify("Study failed", job.error or "", color="red", seconds=None)
            elif self.paused:
                self.live.content += "\n\nResume continues from the last generation."

    # ------------------------------------------------------------------ live state
    def _monitor(self) -> None:
        while not self._stop.wait(POLL_S):
            if self.running:
                try:
                    self.refresh()
                except Exception as e:  # a half-written file: try again next tick
                    self.ctx.errors.append(f"study monitor: {type(e).__name__}: {e}")

    def refresh(self) -> None:
        """Read the archive and update the live numbers and the front."""
        with self._refresh_lock:      # monitor, job and GUI threads all refresh: one at a time, newest last
            self._refresh()

    def _refresh(self) -> None:
        arch = self.archive_path
        if arch is None:
            return
        st = bridge.read_study_state(arch, self._ref_point)
        with self._lock:
            if self._ref_point is None and st.ref_point is not None:
                self._ref_point = st.ref_point
            self.state = st
        self.ctx.publish("study", bridge.LoadedStudy(self.spec, st, tuple(self._objective_names())))
        j = self.job
        what = "running" if self.running else ("paused" if self.paused else "cancelled" if self.cancelled else
                                                 (st.stop_reason and f"stopped ({st.stop_reason})") or "idle")
        msg = j.message if j is not None and self.running else ""
        hv = "—" if st.hypervolume is None else f"{st.hypervolume:.4g}"
        sp = "—" if st.spread is None else f"{st.spread:.4g}"
        self.live.content = (f"**{what}** {msg}\n\n| generation | evaluations | cache hits | infeasible | failed | "
                             f"spread Δ | hypervolume |\n|---|---|---|---|---|---|---|\n"
                             f"| {max(st.generation, 0)} / {self.spec.generations} | {st.evaluations} | "
                             f"{st.cache_hits} | {st.infeasible} | {st.failed} | {sp} | {hv} |"
                             + (f"\n\n{st.problems}" if st.problems else ""))
        self._draw_history(st)
        self._update_front()

    # ------------------------------------------------------------------ APOF browser
    def _objective_names(self) -> list[str]:
        return [o.output for o in self.spec.objectives] if self.spec is not None else []

    def _setup_front_controls(self) -> None:
        names = self._objective_names()
        opts = tuple(names) or ("(none)",)
        with self.ctx.programmatic():
            for k, d in enumerate((self.ax_x, self.ax_y, self.ax_z)):
                d.options = opts + (("(none)",) if k == 2 else ())
                d.value = opts[k] if k < len(names) else "(none)" if k == 2 else opts[0]
            self.color_by.options = opts
            self.color_by.value = opts[-1]
            self.size_by.options = ("(none)",) + opts
            self.size_by.value = "(none)"
            cols = ("id", "gen", *[v.name for v in self.spec.variables], *names)
            self.sort_by.options = cols
            self.sort_by.value = names[0] if names else "id"

    def _build_filters(self) -> None:
        for lo, hi in self._filter_boxes.values():
            lo.remove()
            hi.remove()
        self._filter_boxes = {}
        gui = self.ctx.gui
        with self.filters_folder:
            for n in self._objective_names():
                lo = gui.add_text(f"{n} ≥", initial_value="")
                hi = gui.add_text(f"{n} ≤", initial_value="")
                lo.on_update(lambda _: self._update_front(force=True))
                hi.on_update(lambda _: self._update_front(force=True))
                self._filter_boxes[n] = (lo, hi)

    def filter_steps(self) -> list[dict]:
        steps = []
        for n, (lo, hi) in self._filter_boxes.items():
            a = _num_or_none(lo.value, f"filter {n} ≥")
            b = _num_or_none(hi.value, f"filter {n} ≤")
            if a is not None or b is not None:
                steps.append({"field": n, "low": a, "high": b})
        return steps

    def _update_front(self, force: bool = False) -> None:
        st = self.state
        if st is None or self.spec is None:
            return
        from solvers.insight import funnel
        xl = np.array([v.lower for v in self.spec.variables])
        xu = np.array([v.upper for v in self.spec.variables])
        try:
            steps = self.filter_steps()
        except ValueError as e:
            self.funnel_md.content = f"**Filter refused:** {e}"
            return
        key = (len(st.records), json.dumps(steps))
        if key == self._front_key and not force:
            return
        self._front_key = key
        rows, front = funnel(list(st.records), steps, self.spec.duplicate_tolerance, xl, xu)
        front = [r for r in front if r.get("outputs")]
        same = [r["id"] for r in front] == [r["id"] for r in self.front]
        with self._lock:
            self.front = front
        self.funnel_md.content = ("| step | criteria | remaining |\n|---|---|---|\n"
                                  + "\n".join(f"| {r['step']} | {r['criteria']} | {r['remaining']} |" for r in rows))
        ids = tuple(f"{r['id']}" for r in self.front) or ("(none)",)
        with self.ctx.programmatic():
            cur = self.point.value
            self.point.options = ("(none)",) + ids if ids != ("(none)",) else ids
            self.point.value = cur if cur in self.point.options else "(none)"
        self.front_md.content = f"Front: **{len(self.front)}** designs shown (click a sphere in view *Front*)."
        self._draw_table()
        if not same or force or not self._nodes:   # redraw only when the front changed
            self._draw_front(force=True)

    def _axis_values(self, name: str) -> np.ndarray:
        if name == "(none)":
            return np.zeros(len(self.front))
        return np.array([float(r["outputs"][name]) for r in self.front])

    @staticmethod
    def _unit(v: np.ndarray) -> np.ndarray:
        lo, hi = (float(v.min()), float(v.max())) if len(v) else (0.0, 1.0)
        return (v - lo) / (hi - lo) if hi > lo else np.full_like(v, 0.5)

    def _draw_front(self, force: bool = False) -> None:
        if self.ctx.applying and not force:
            return
        with self._lock:
            front = list(self.front)
            sc = self.ctx.scene
            for h in self._nodes.values():
                h.remove()
            self._nodes = {}
            if not front:
                self._draw_legend(None, 0.0, 0.0)
                return
            x = self._unit(self._axis_values(self.ax_x.value)) * FRONT_BOX_M
            y = self._unit(self._axis_values(self.ax_y.value)) * FRONT_BOX_M
            z = -self._unit(self._axis_values(self.ax_z.value)) * FRONT_BOX_M if self.ax_z.value != "(none)" \
                else np.zeros(len(front))
            c = self._unit(self._axis_values(self.color_by.value))
            s = self._unit(self._axis_values(self.size_by.value)) if self.size_by.value != "(none)" \
                else np.full(len(front), 0.5)
            with self.ctx.server.atomic():
                for k, r in enumerate(front):
                    rid = int(r["id"])
                    sel = rid == self.selected_id
                    h = sc.add_icosphere(f"/front/p{rid}", radius=(0.006 + 0.008 * s[k]) * (1.6 if sel else 1.0),
                                         color=(230, 30, 30) if sel else _viridis(c[k]),
                                         position=(float(x[k]), float(y[k]), float(z[k])), subdivisions=2)
                    h.on_click(lambda ev, rid=rid: self.select(rid))
                    self._nodes[rid] = h
                cv = self._axis_values(self.color_by.value)
                if self.color_by.value == "(none)" or not len(cv):
                    self._draw_legend(None, 0.0, 0.0)
                else:
                    self._draw_legend(self.color_by.value, float(cv.min()), float(cv.max()))
            self._plots(front)

    def _draw_legend(self, name: Optional[str], low: float, high: float) -> None:
        """The colour bar of the front's spheres in the scene, beside the 0.3 m cube: LEGEND_STEPS
        viridis boxes from ``low`` (bottom) to ``high`` (top) of objective ``name`` (raw output),
        labelled with the name and both ends. ``name`` None removes it."""
        for h in self._legend_nodes:
            h.remove()
        self._legend_nodes = []
        self.legend = None
        if name is None:
            return
        sc = self.ctx.scene
        n, h_m = LEGEND_STEPS, FRONT_BOX_M / LEGEND_STEPS
        x0, y0 = FRONT_BOX_M + 0.06, 0.0
        cols = []
        for k in range(n):
            u = (k + 0.5) / n
            col = _viridis(u)
            cols.append(col)
            self._legend_nodes.append(sc.add_box(f"/front/legend/b{k}", color=col, dimensions=(0.012, 0.012, h_m),
                                                 position=(x0, y0, -(k + 0.5) * h_m)))   # up is −z
        same = high <= low
        lo_txt = f"{low:.4g}" if not same else f"{low:.4g} (all equal)"
        self._legend_nodes.append(sc.add_label("/front/legend/name", f"colour: {name}",
                                               position=(x0, y0, -FRONT_BOX_M - 0.03)))
        self._legend_nodes.append(sc.add_label("/front/legend/high", f"{high:.4g}", position=(x0 + 0.015, y0,
                                                                                              -FRONT_BOX_M)))
        self._legend_nodes.append(sc.add_label("/front/legend/low", lo_txt, position=(x0 + 0.015, y0, 0.0)))
        self.legend = {"objective": name, "low": low, "high": high, "colors": tuple(cols),
                       "bottom_color": _viridis(0.0), "top_color": _viridis(1.0)}

    def _plots(self, front: list) -> None:
        import plotly.graph_objects as go
        from plotly.subplots import make_subplots
        names = self._objective_names()
        pairs = [(a, b) for i, a in enumerate(names) for b in names[i + 1:]][:6]
        if not pairs:
            return
        cols = min(2, len(pairs))
        rows = (len(pairs) + cols - 1) // cols
        fig = make_subplots(rows=rows, cols=cols, horizontal_spacing=0.15, vertical_spacing=0.12)
        cvals = [float(r["outputs"][self.color_by.value]) for r in front] if self.color_by.value in names else None
        for k, (a, b) in enumerate(pairs):
            rr, cc = k // cols + 1, k % cols + 1
            fig.add_trace(go.Scatter(x=[r["outputs"][a] for r in front], y=[r["outputs"][b] for r in front],
                                     mode="markers", text=[f"design {r['id']}" for r in front],
                                     marker=dict(size=6, color=cvals, colorscale="Viridis",
                                                 showscale=k == 0 and cvals is not None,
                                                 colorbar=dict(title=dict(text=self.color_by.value), len=0.8)),
                                     showlegend=False),
                          row=rr, col=cc)
            sel = [r for r in front if r["id"] == self.selected_id]
            if sel:
                fig.add_trace(go.Scatter(x=[sel[0]["outputs"][a]], y=[sel[0]["outputs"][b]], mode="markers",
                                         marker=dict(size=12, color="red", symbol="x"), showlegend=False),
                              row=rr, col=cc)
            fig.update_xaxes(title_text=a, row=rr, col=cc)
            fig.update_yaxes(title_text=b, row=rr, col=cc)
        fig.update_layout(margin=dict(l=40, r=10, t=10, b=40), height=260 * rows)
        if self._plot is not None:
            self._plot.remove()
        with self.plots_folder:
            self._plot = self.ctx.gui.add_plotly(fig, aspect=cols / rows * 1.1)

    def _draw_history(self, st) -> None:
        """Hypervolume and the best composed objective per generation (plotly), redrawn when the
        archive grew (live while the study runs)."""
        key = (len(st.records), st.ref_point)
        if key == self._history_key or not st.records:
            return
        self._history_key = key
        import plotly.graph_objects as go
        from plotly.subplots import make_subplots
        h = bridge.study_history(st.records, st.ref_point)
        self.history = h
        names = self._objective_names()
        fig = make_subplots(rows=2, cols=1, shared_xaxes=True, vertical_spacing=0.08,
                            subplot_titles=("hypervolume (fixed reference point)", "best F per objective"))
        fig.add_trace(go.Scatter(x=h["generation"], y=h["hypervolume"], mode="lines+markers", name="hypervolume",
                                 line=dict(color="#1f77b4")), row=1, col=1)
        for j, n in enumerate(names):
            fig.add_trace(go.Scatter(x=h["generation"], y=[b[j] if b and b[j] is not None else None
                                                           for b in h["best"]] if h["best"] else [],
                                     mode="lines+markers", name=f"best {n}"), row=2, col=1)
        fig.update_xaxes(title_text="generation", row=2, col=1)
        fig.update_layout(margin=dict(l=45, r=10, t=30, b=40), height=380,
                          legend=dict(orientation="h", y=-0.25))
        if self._history_plot is not None:
            self._history_plot.remove()
        with self.history_folder:
            self._history_plot = self.ctx.gui.add_plotly(fig, aspect=1.2)

    def _draw_table(self) -> None:
        """The trial table: the front's designs (the spheres, after the filters) sorted by the chosen
        column; the selected design is marked ▶ and the Design dropdown lists them in this order."""
        if self.spec is None:
            return
        cols = [v.name for v in self.spec.variables] + self._objective_names()
        rows = bridge.trial_rows(self.front, cols, self.sort_by.value, bool(self.descending.value))
        self.table_ids = [r["id"] for r in rows]
        head = "| | id | gen | " + " | ".join(cols) + " |\n|---|---|---|" + "---|" * len(cols)
        body = "\n".join(("| ▶ |" if r["id"] == self.selected_id else "| |") + f" {r['id']} | {r['gen']} | "
                         + " | ".join("–" if r.get(c) is None else f"{r[c]:.4g}" for c in cols) + " |"
                         for r in rows[:25])
        more = f"\n\n… and {len(rows) - 25} more (filter or sort to see them)" if len(rows) > 25 else ""
        self.table_md.content = (f"{head}\n{body}{more}" if rows else "No designs on the front yet.")
        opts = ("(none)",) + tuple(str(i) for i in self.table_ids)
        if tuple(self.point.options) != opts:
            with self.ctx.programmatic():
                cur = self.point.value
                self.point.options = opts
                self.point.value = cur if cur in opts else "(none)"

    def _on_point(self, _) -> None:
        if self.ctx.applying or self.point.value == "(none)":
            return
        self.select(int(self.point.value))

    def select(self, rid: int) -> None:
        """Select design ``rid`` of the archive: show it and load it (solid or animation)."""
        rec = next((r for r in (self.state.records if self.state else ()) if int(r["id"]) == rid), None)
        if rec is None:
            return
        with self._lock:
            self.selected_id, self.selected_record = rid, rec
        if self.point.value != str(rid) and str(rid) in self.point.options:
            with self.ctx.programmatic():
                self.point.value = str(rid)
        ins = "\n".join(f"| {k} | {v:.5g} |" for k, v in rec["inputs"].items())
        outs = "\n".join(f"| {k} | {v:.5g} |" for k, v in (rec.get("outputs") or {}).items())
        self.selected_md.content = (f"**Design {rid}** (generation {rec['gen']})\n\n| input | value |\n|---|---|\n"
                                    f"{ins}\n\n| output | value |\n|---|---|\n{outs}")
        self._draw_front(force=True)
        self._draw_table()
        try:
            self._load_design(rec)
        except ValueError as e:
            self.selected_md.content += f"\n\n**Could not load this design:** {e}"
        self.ctx.set_ui(study_selected=rid)

    def _load_design(self, rec: dict) -> None:
        """Put the record's design into the session: a CCM design (the Designer shows its solid) or a
        wing with its DSNM run (the DSNM tab plays it; a cached run per design under results/ is reused)."""
        kind = bridge.study_design_kind(self.spec.family)
        params = dict(self.spec.family_params)
        if kind == "ccm":
            d = bridge.ccm_design_of_record(self.spec.family, params, rec["inputs"])
            changes = {"design": d, "presets": {**self.ctx.session.presets, "design": None}}
            fe = self._fe_result(rec)
            if fe is not None:      # an FE study: the record is the design's FE result
                changes["results"] = {**self.ctx.session.results, "fe": fe}
            self.ctx.change(**changes)
            self.loaded_ids.append(int(rec["id"]))
            self.selected_md.content += "\n\nIts solid is in the **Designer** (view CCM)." + (
                "\n\nIts FE result (from the archive) is in the **FE** tab; its CJ (FE) goes into the wing's "
                "selected placement and the wing's DSNM runs (*Wing kinematics of this design* below)."
                if fe is not None else "")
            self.kin_btn.disabled = fe is None
            if fe is not None:
                if self.wing_kinematics() is None:
                    self.kin_md.content = ("A CJ or DSNM run is in progress; press *Wing kinematics of this "
                                           "design* after it." if self.dsnm_job is not None
                                           and not self.dsnm_job.finished else self.kin_md.content)
        elif kind == "dsnm":
            wing = bridge.dsnm_layout_of_record(params, rec["inputs"])
            self.ctx.change(wing=wing, presets={**self.ctx.session.presets, "wing": None})
            self.loaded_ids.append(int(rec["id"]))
            cache = self.ctx.store.folder / "results" / f"study-{self.spec.name}-d{int(rec['id'])}.npz"
            rel = f"results/{cache.name}"
            summary = {"objectives": rec.get("outputs") or {}}
            if cache.exists():      # a trajectory already computed for this design
                self._store_run(rel, summary)
                self.selected_md.content += "\n\nIts wing is animating (cached trajectory) — see the **DSNM** tab."
                return
            if self.dsnm_job is not None and not self.dsnm_job.finished:
                self.selected_md.content += "\n\nA DSNM run is in progress; select the design again after it."
                return
            cache.parent.mkdir(parents=True, exist_ok=True)
            cyc = int(params.get("cycles") or self.ctx.session.dsnm.get("cycles", 6))

            def done(job: "Job") -> None:
                if job.state.value != "done":
                    self.selected_md.content += f"\n\n**Its DSNM run {job.state.value}:** {job.error}"
                    return
                self._store_run(rel, job.result)

            self.dsnm_job = self.ctx.submit(bridge.run_dsnm_job, wing, cyc, str(cache),
                                            name=f"DSNM of design {rec['id']}, {cyc} cycles", on_done=done)
            self.selected_md.content += (f"\n\nRunning its DSNM ({cyc} cycles) — the wing animates "
                                         f"when it is done (**DSNM** tab).")

    def _fe_result(self, rec: dict) -> Optional[dict]:
        """The session result reference of an FE-study record (None: not an FE study, or the
        archive is not inside the sessions folder, where session results must live)."""
        arch = self.archive_path
        if arch is None or self.spec.family not in bridge.FE_FAMILIES:
            return None
        try:
            rel = arch.resolve().relative_to(self.ctx.store.folder.resolve()).as_posix()
        except ValueError:
            return None
        return bridge.fe_result_of_record(self.spec, rec, rel)

    def wing_kinematics(self) -> Optional["Job"]:
        """"Wing kinematics of this design" (a CCM design of an FE study): its CJ from the FE on the
        study's mesh (``actions.make_compliant_joint``: the CJ load cases of ``workbench cj``) into the
        session wing's selected placement, then the DSNM of that wing; the DSNM tab plays it.
        Started by selecting such a design, and by its button. Returns the CJ job (None when nothing
        is selected, a run is in progress or the wing has no CJ to replace)."""
        rec = self.selected_record
        if rec is None or self.spec is None or bridge.study_design_kind(self.spec.family) != "ccm":
            return None
        if self.dsnm_job is not None and not self.dsnm_job.finished:
            return None
        mesh = "coarse" if (self.spec.family_params.get("size_mm") is not None
                            and rec.get("fidelity") != "confirm") else "default"
        steps = int(self.spec.family_params.get("n_steps", 10))
        rid = int(rec["id"])
        self.kin_md.content = f"Design {rid}: its CJ from the FE ({mesh} mesh, {steps} load steps)…"

        def failed(job: "Job") -> None:
            self.kin_md.content = f"**Its CJ {job.state.value}:** {job.error}"

        def with_cj(res: dict) -> None:
            wing = self.ctx.session.wing
            cyc = int(self.ctx.session.dsnm.get("cycles", 6))
            cache = self.ctx.store.folder / "results" / f"study-{self.spec.name}-d{rid}-wing.npz"
            cache.parent.mkdir(parents=True, exist_ok=True)
            self.kin_md.content = (f"Design {rid}: CJ kφφ {res['joint']['ks_nm_per_rad'][0][0]:.4g} N·m/rad in the "
                                   f"wing; running its DSNM ({cyc} cycles)…")

            def done(job: "Job") -> None:
                if job.state.value != "done":
                    self.kin_md.content += f"\n\n**Its DSNM run {job.state.value}:** {job.error}"
                    return
                self._store_run(f"results/{cache.name}", job.result)
                self.kin_md.content += "\n\nIts wing is animating — see the **DSNM** tab."

            self.dsnm_job = self.ctx.submit(bridge.run_dsnm_job, wing, cyc, str(cache),
                                            name=f"DSNM of the wing with design {rid}'s CJ", on_done=done)

        self.dsnm_job = actions.make_compliant_joint(self.ctx, mesh, steps, on_result=with_cj, on_error=failed)
        return self.dsnm_job

    def _store_run(self, rel: str, summary: dict) -> None:
        """The session's DSNM run becomes ``rel`` (the DSNM tab hears it and plays it) in view Wing."""
        self.ctx.change(results={**self.ctx.session.results, "dsnm": {"kind": "dsnm", "file": rel,
                                                                       "summary": summary}})
        self.ctx.show_view("Wing")

    def stop(self) -> None:
        self._stop.set()
        self.runner.shutdown(cancel=True)
