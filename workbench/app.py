"""The browser workbench (viser): app shell, shared session state, jobs, notifications.

One :class:`WorkbenchApp` owns one viser server, one :class:`~workbench.session.SessionStore`
(the sessions folder), the current :class:`~workbench.session.Session` and one
:class:`~workbench.jobs.JobRunner`. Every GUI element lives on the server (not
per client), so all browser tabs show and edit the same state. The app holds no
physics: panels call ``geometry`` for live solids and run solvers as background
jobs (``workbench.bridge`` holds the job functions).

Scene frame: the project's axes (x forward, y to the right wing tip, z down,
SPEC §1), metres; the viewer's up direction is −z.
"""
from __future__ import annotations

import sys
import threading
import time
from dataclasses import replace
from pathlib import Path
from typing import Any, Callable, Optional

import viser

from .jobs import Job, JobRunner, JobState
from .session import Session, SessionStore

__all__ = ["WorkbenchApp", "default_session"]

AUTOSAVE_PERIOD_S = 5.0


def default_session() -> Session:
    """A new session: the FSCM474A design and the GA10-41 wing when those presets exist."""
    from . import bridge
    return Session(name="untitled", design=bridge.default_design_dict(), wing=bridge.default_wing_dict(),
                   presets={"design": bridge.DEFAULT_DESIGN_PRESET, "wing": bridge.DEFAULT_WING_PRESET})


class WorkbenchApp:
    """The workbench server. ``WorkbenchApp(session_path)`` starts serving at once.

    session_path: a session file to open (its folder becomes the sessions
        folder), or None for a new session in ``sessions_dir`` (default ./sessions).
    host, port: where to listen (127.0.0.1 by default: local only; nothing is
        shared through a tunnel).
    """

    def __init__(self, session_path: str | Path | None = None, *, host: str = "127.0.0.1", port: int = 8080,
                 sessions_dir: str | Path | None = None, verbose: bool = False, max_workers: int = 1,
                 autosave: bool = True) -> None:
        self._lock = threading.RLock()
        self.errors: list[str] = []   # tracebacks of GUI-side failures (also printed to stderr)
        self._tl = threading.local()
        self.dirty = False
        if session_path is not None:
            session_path = Path(session_path)
            self.store = SessionStore(sessions_dir if sessions_dir is not None else session_path.resolve().parent)
            self.session = self.store.open(session_path.name if sessions_dir is None else session_path)
        else:
            self.store = SessionStore(sessions_dir if sessions_dir is not None else Path.cwd() / "sessions")
            self.session = default_session()
        self.jobs = JobRunner(max_workers=max_workers, on_update=self._on_job_update)
        self._job_done_cbs: dict[int, Callable[[Job], None]] = {}

        self.server = viser.ViserServer(host=host, port=port, label="CCM workbench", verbose=verbose)
        self.server.gui.configure_theme(show_share_button=False, show_logo=False, control_width="large",
                                        dark_mode=False)
        self.server.scene.set_up_direction("-z")
        self.server.scene.add_grid("/grid", width=1.2, height=1.2, cell_size=0.05, plane="xy",
                                   position=(0.0, 0.3, 0.05))
        self._build_gui()
        self.server.on_client_connect(self._on_connect)
        self.apply_session(self.session)
        self.dirty = False
        self._stop = threading.Event()
        self._autosave_thread = None
        if autosave:
            self._autosave_thread = threading.Thread(target=self._autosave_loop, name="autosave", daemon=True)
            self._autosave_thread.start()

    # -------------------------------------------------------------- GUI shell
    def _build_gui(self) -> None:
        from .panels.designer import DesignerPanel
        from .panels.dsnm import DsnmPanel
        from .panels.session_panel import SessionPanel
        from .panels.fe import FePanel
        from .panels.insight import InsightPanel
        from .panels.recordings import RecordingsPanel
        from .panels.study import StudyPanel
        from .panels.wing import WingPanel
        gui = self.server.gui
        self.status_md = gui.add_markdown("")
        self.view = gui.add_dropdown("View", ("CCM", "Wing", "Front"), initial_value="CCM")
        self.view.on_update(lambda _: self._on_view())
        self.tabs = gui.add_tab_group()
        with self.tabs.add_tab("Designer", viser.Icon.CUBE):
            self.designer = DesignerPanel(self)
        with self.tabs.add_tab("Wing", viser.Icon.FEATHER):
            self.wing = WingPanel(self)
        with self.tabs.add_tab("DSNM", viser.Icon.PLAYER_PLAY):
            self.dsnm = DsnmPanel(self)
        with self.tabs.add_tab("FE", viser.Icon.GRID_DOTS):
            self.fe = FePanel(self)
        with self.tabs.add_tab("Study", viser.Icon.CHART_DOTS):
            self.study = StudyPanel(self)
        with self.tabs.add_tab("Insight", viser.Icon.BULB):
            self.insight = InsightPanel(self)
        with self.tabs.add_tab("Recordings", viser.Icon.VIDEO):
            self.recordings = RecordingsPanel(self)
        with self.tabs.add_tab("Session", viser.Icon.DEVICE_FLOPPY):
            self.session_panel = SessionPanel(self)
        with gui.add_folder("Jobs", expand_by_default=True):
            self.job_md = gui.add_markdown("No jobs yet.")
            self.job_bar = gui.add_progress_bar(0.0, visible=False, animated=True)
            self.job_cancel = gui.add_button("Cancel job", color="red", visible=False)
            self.job_cancel.on_click(lambda _: self.cancel_jobs())
        self._update_status()

    def show_view(self, view: str) -> None:
        """Switch the 3D view to "CCM" or "Wing" (only when it changes: cameras reset then)."""
        if self.view.value != view:
            self.view.value = view

    def _on_view(self) -> None:
        v = self.view.value
        if not self.applying:
            self.set_ui(tab={"CCM": "designer", "Wing": "wing", "Front": "study"}[v])
        self.designer.set_visible(v == "CCM")
        self.wing.set_visible(v == "Wing")
        self.study.set_visible(v == "Front")
        for c in self.server.get_clients().values():
            self._frame_camera(c)

    def _frame_camera(self, client: viser.ClientHandle) -> None:
        pos, look = self._view_camera()
        client.camera.position = pos      # viser: set position first, then look_at
        client.camera.look_at = look

    def _view_camera(self) -> tuple[tuple, tuple]:
        if self.view.value == "CCM":
            return (0.07, -0.03, -0.05), (0.0, 0.025, 0.0)
        if self.view.value == "Front":
            return (0.55, -0.3, -0.45), (0.15, 0.15, -0.12)
        return (0.45, -0.2, -0.5), (0.0, 0.28, 0.0)

    def _on_connect(self, client: viser.ClientHandle) -> None:
        cam = self.session.ui.get("camera")
        try:
            if cam:
                client.camera.up_direction = tuple(cam["up"])
                client.camera.position = tuple(cam["position"])
                client.camera.look_at = tuple(cam["look_at"])
            else:
                self._frame_camera(client)
        except Exception:  # a client that left while connecting
            return

        @client.camera.on_update
        def _(cam_handle) -> None:
            with self._lock:
                ui = dict(self.session.ui)
                ui["camera"] = {"position": [float(v) for v in cam_handle.position],
                                "look_at": [float(v) for v in cam_handle.look_at],
                                "up": [float(v) for v in cam_handle.up_direction]}
                self.session = replace(self.session, ui=ui)

    # -------------------------------------------------------------- state
    @property
    def _applying(self) -> int:
        """Depth of programmatic GUI updates on *this* thread (viser runs update callbacks
        synchronously in the setter, so our own sets are recognised; other threads' user
        edits are not suppressed)."""
        return getattr(self._tl, "n", 0)

    @_applying.setter
    def _applying(self, n: int) -> None:
        self._tl.n = n

    @property
    def applying(self) -> bool:
        """True while the GUI is being set from a session (panels ignore their callbacks)."""
        return self._applying > 0

    def apply_session(self, session: Session) -> None:
        """Show ``session`` in every panel (used at start and when a file is opened)."""
        with self._lock:
            self._applying += 1
            try:
                self.session = session
                self.designer.load(session)
                self.wing.load(session)
                self.dsnm.load(session)
                self.session_panel.load(session)
                self.study.load(session)
                tab = session.ui.get("tab")
                self.view.value = "Wing" if tab in ("wing", "dsnm") else "Front" if tab == "study" else "CCM"
                self._on_view()
            finally:
                self._applying -= 1
            self._update_status()

    def update_session(self, **changes: Any) -> Session:
        """Replace fields of the current session (from a panel) and mark it unsaved."""
        with self._lock:
            self.session = replace(self.session, **changes)
            self.dirty = True
            self._update_status()
            return self.session

    def set_ui(self, **ui: Any) -> None:
        with self._lock:
            self.update_session(ui={**self.session.ui, **ui})

    def _update_status(self) -> None:
        name = self.store.current.name if self.store.current is not None else "(not saved yet)"
        mark = " — *unsaved changes*" if self.dirty else ""
        self.status_md.content = f"**Session** `{name}`{mark}"

    def _autosave_loop(self) -> None:
        while not self._stop.wait(AUTOSAVE_PERIOD_S):
            if self.dirty:
                try:
                    with self._lock:
                        s = self.session
                    self.store.autosave(s)
                except Exception as e:  # never let autosave take the app down
                    self.notify("Autosave failed", str(e), color="red")

    # -------------------------------------------------------------- notifications
    def notify(self, title: str, body: str, color: str | None = None, seconds: float | None = 6.0) -> None:
        """Show a notification in every connected browser tab."""
        for c in list(self.server.get_clients().values()):
            try:
                c.add_notification(title, body, color=color, auto_close_seconds=seconds)
            except Exception:
                pass

    # -------------------------------------------------------------- jobs
    def submit(self, fn: Callable[..., Any], *args: Any, name: str, on_done: Callable[[Job], None] | None = None,
               **kwargs: Any) -> Job:
        """Run ``fn`` as a background job; ``on_done(job)`` runs (in a thread) when it ends."""
        job = self.jobs.submit(fn, *args, name=name, **kwargs)
        if on_done is not None:
            self._job_done_cbs[job.id] = on_done
        self.notify(f"Started: {name}", "running in the background", seconds=3.0)
        return job

    def cancel_jobs(self) -> None:
        for j in self.jobs.jobs():
            if not j.finished:
                j.cancel(wait=False)

    def _on_job_update(self, job: Job) -> None:
        active = [j for j in self.jobs.jobs() if not j.finished]
        if active:
            j = active[0]
            more = f" (+{len(active) - 1} queued)" if len(active) > 1 else ""
            self.job_md.content = f"**{j.name}** — {j.state.value}: {j.message}{more}"
            self.job_bar.value = float(100.0 * j.fraction)
            self.job_bar.visible = True
            self.job_cancel.visible = True
        else:
            self.job_bar.visible = False
            self.job_cancel.visible = False
        if job.finished:
            if job.state is JobState.DONE:
                self.notify(f"Finished: {job.name}", "done", color="green")
            elif job.state is JobState.FAILED:
                self.notify(f"Failed: {job.name}", job.error or "unknown error", color="red", seconds=None)
            else:
                self.notify(f"Cancelled: {job.name}", job.error or "", color="yellow")
            if not active:
                self.job_md.content = f"Last job **{job.name}**: {job.state.value}" + (
                    f" — {job.error}" if job.error and job.state is not JobState.DONE else "")
            cb = self._job_done_cbs.pop(job.id, None)
            if cb is not None:
                threading.Thread(target=self._run_done_cb, args=(cb, job), daemon=True).start()

    def _run_done_cb(self, cb: Callable[[Job], None], job: Job) -> None:
        try:
            cb(job)
        except Exception as e:
            import traceback
            self.errors.append(traceback.format_exc())
            print(self.errors[-1], file=sys.stderr)
            self.notify(f"Could not show the result of {job.name}", f"{type(e).__name__}: {e}", color="red",
                        seconds=None)

    # -------------------------------------------------------------- lifecycle
    @property
    def url(self) -> str:
        host = self.server.get_host()
        if host in ("0.0.0.0", "::", ""):
            host = "127.0.0.1"
        return f"http://{host}:{self.server.get_port()}"

    def stop(self) -> None:
        """Stop animation, jobs (their processes are killed) and the server."""
        self._stop.set()
        try:
            self.dsnm.stop()
        except Exception:
            pass
        self.designer.stop()
        for p in (self.study, self.recordings):
            try:
                p.stop()
            except Exception:
                pass
        self.jobs.shutdown(cancel=True)
        self.server.stop()

    def serve_forever(self) -> None:
        try:
            while True:
                time.sleep(3600)
        except KeyboardInterrupt:
            pass
        finally:
            self.stop()
