"""The browser workbench (viser): app shell, shared session state, jobs, notifications.

One :class:`WorkbenchApp` owns one viser server, one :class:`~workbench.session.SessionStore`
(the sessions folder), the current :class:`~workbench.session.Session` and one
:class:`~workbench.jobs.JobRunner`. Every GUI element lives on the server (not
per client), so all browser tabs show and edit the same state. The app holds no
physics: panels call ``geometry`` for live solids and run solvers as background
jobs (``workbench.bridges`` hold the job functions).

Panels talk through the session, never to each other: each gets a
:class:`PanelContext` (read and change the session, listen to its changes, submit a
job, notify, show a view, and the shared scene views) and reacts to the session
changes other panels (or opening a file) make. GUI values the program sets are set
inside ``with app.programmatic():`` so the panels' own update callbacks ignore them.

Scene frame: the project's axes (x forward, y to the right wing tip, z down,
SPEC §1), metres; the viewer's up direction is −z.
"""
from __future__ import annotations

import sys
import threading
import time
from contextlib import contextmanager
from dataclasses import replace
from pathlib import Path
from typing import Any, Callable, Iterator, Optional

import viser

from .jobs import Job, JobRunner, JobState
from .session import SESSION_FIELDS, Session, SessionStore

__all__ = ["WorkbenchApp", "PanelContext", "default_session"]

AUTOSAVE_PERIOD_S = 5.0


#: listener of session changes: (the new session, the names of the fields that changed)
SessionListener = Callable[[Session, frozenset], None]


def default_session() -> Session:
    """A new session: the FSCM474A design and the GA10-41 wing when those presets exist."""
    from .bridges import ccm, common, wing
    return Session(name="untitled", design=ccm.default_design_dict(), wing=wing.default_wing_dict(),
                   presets={"design": common.DEFAULT_DESIGN_PRESET, "wing": common.DEFAULT_WING_PRESET})


class PanelContext:
    """What a panel may do — the narrow door between a panel and the rest of the app.

    Read the session (``session``) and change it (``change``, ``set_ui``: every other
    panel's listener hears it), listen to changes made elsewhere (``on_session``),
    run a background job (``submit``), notify every browser tab (``notify``), switch the
    3D view (``show_view``), set GUI values as the program (``programmatic``), and use
    the shared scene views (``views``: ``"wing"`` the wing/benchtop drawing) and the
    sessions folder (``store``). ``gui``/``scene`` build the panel's own controls and nodes.
    """

    def __init__(self, app: "WorkbenchApp", name: str) -> None:
        self._app = app
        self.name = name
        self.server = app.server
        self.gui = app.server.gui
        self.scene = app.server.scene
        self.store = app.store
        self.views = app.views
        self.errors = app.errors

    @property
    def session(self) -> Session:
        return self._app.session

    @property
    def applying(self) -> bool:
        """True inside ``programmatic()`` on this thread (a GUI value the program set, not the user)."""
        return self._app.applying

    def programmatic(self):
        return self._app.programmatic()

    def change(self, **changes: Any) -> Session:
        """Replace fields of the session (marks it unsaved); the other panels' listeners hear it."""
        return self._app.update_session(_source=self.name, **changes)

    def set_ui(self, **ui: Any) -> Session:
        return self._app.set_ui(_source=self.name, **ui)

    def on_session(self, listener: SessionListener) -> None:
        """Call ``listener(session, changed_fields)`` after every change made by *another* panel or
        by opening a session (then every field has changed). Runs inside ``programmatic()``."""
        self._app._listeners.append((self.name, listener))

    def publish(self, topic: str, value: Any) -> None:
        """Share a value that is not part of the session (e.g. ``"study"``: the loaded study and its
        archive state); subscribers of ``topic`` in other panels are called with it."""
        self._app._publish(self.name, topic, value)

    def latest(self, topic: str) -> Any:
        """The last value published on ``topic`` (None before any)."""
        return self._app._topics.get(topic)

    def subscribe(self, topic: str, fn: Callable[[Any], None]) -> None:
        self._app._subs.append((self.name, topic, fn))

    def submit(self, fn: Callable[..., Any], *args: Any, name: str,
               on_done: Callable[[Job], None] | None = None, **kwargs: Any) -> Job:
        return self._app.submit(fn, *args, name=name, on_done=on_done, **kwargs)

    def notify(self, title: str, body: str, color: str | None = None, seconds: float | None = 6.0) -> None:
        self._app.notify(title, body, color=color, seconds=seconds)

    def show_view(self, view: str) -> None:
        self._app.show_view(view)

    def open_session(self, session: Session, *, dirty: bool = False) -> None:
        """Show ``session`` in every panel (a file opened or recovered); ``dirty``: unsaved."""
        self._app.apply_session(session)
        self._app.dirty = dirty
        self._app._update_status()

    def mark_saved(self) -> None:
        self._app.dirty = False
        self._app._update_status()

    def result_name(self) -> str:
        """The session's file name to derive result file names from ("untitled" before it is saved)."""
        return self.store.current.name if self.store.current is not None else "untitled"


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
        self._listeners: list[tuple[str, SessionListener]] = []
        self._topics: dict[str, Any] = {}
        self._subs: list[tuple[str, str, Callable[[Any], None]]] = []

        self.server = viser.ViserServer(host=host, port=port, label="CCM workbench", verbose=verbose)
        self.server.gui.configure_theme(show_share_button=False, show_logo=False, control_width="large",
                                        dark_mode=False)
        self.server.scene.set_up_direction("-z")
        self._add_floor()
        from .views.wing import WingView
        self.views = {"wing": WingView(self.server.scene)}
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
        from .views.wing import CAMERA_PRESETS
        self.camera_btns = gui.add_button_group("Camera", CAMERA_PRESETS)
        self.camera_btns.on_click(lambda ev: self.set_camera(ev.target.value))
        self.tabs = gui.add_tab_group()
        ctx = self.context
        with self.tabs.add_tab("Designer", viser.Icon.CUBE):
            self.designer = DesignerPanel(ctx("designer"))
        with self.tabs.add_tab("Wing", viser.Icon.FEATHER):
            self.wing = WingPanel(ctx("wing"))
        with self.tabs.add_tab("DSNM", viser.Icon.PLAYER_PLAY):
            self.dsnm = DsnmPanel(ctx("dsnm"))
        with self.tabs.add_tab("FE", viser.Icon.GRID_DOTS):
            self.fe = FePanel(ctx("fe"))
        with self.tabs.add_tab("Study", viser.Icon.CHART_DOTS):
            self.study = StudyPanel(ctx("study"))
        with self.tabs.add_tab("Insight", viser.Icon.BULB):
            self.insight = InsightPanel(ctx("insight"))
        with self.tabs.add_tab("Recordings", viser.Icon.VIDEO):
            self.recordings = RecordingsPanel(ctx("recordings"))
        with self.tabs.add_tab("Session", viser.Icon.DEVICE_FLOPPY):
            self.session_panel = SessionPanel(ctx("session"))
        with gui.add_folder("Jobs", expand_by_default=True):
            self.job_md = gui.add_markdown("No jobs yet.")
            self.job_bar = gui.add_progress_bar(0.0, visible=False, animated=True)
            self.job_cancel = gui.add_button("Cancel job", color="red", visible=False)
            self.job_cancel.on_click(lambda _: self.cancel_jobs())
        self._update_status()

    def _add_floor(self) -> None:
        """A 1.4 m floor grid 50 mm below the body (z down) as plain line segments: viser's shader
        grid costs most of a software-rendered (headless, GPU-less) browser's frame time."""
        import numpy as np
        t = np.arange(-0.7, 0.7 + 1e-9, 0.1)
        segs = [[(x, -0.7, 0.05), (x, 0.7, 0.05)] for x in t] + [[(-0.7, y, 0.05), (0.7, y, 0.05)] for y in t]
        self.server.scene.add_line_segments("/grid", np.asarray(segs, np.float32), colors=(205, 205, 210),
                                            line_width=1.0)

    def context(self, name: str) -> PanelContext:
        """A panel's narrow door to the app (``name`` tells whose changes a listener hears)."""
        return PanelContext(self, name)

    def show_view(self, view: str) -> None:
        """Switch the 3D view to "CCM" or "Wing" (only when it changes: cameras reset then)."""
        if self.view.value != view:
            self.view.value = view

    def _on_view(self) -> None:
        v = self.view.value
        if not self.applying:
            self.set_ui(tab={"CCM": "designer", "Wing": "wing", "Front": "study"}[v])
        self.designer.set_visible(v == "CCM")
        self.views["wing"].set_visible(v == "Wing")
        self.study.set_visible(v == "Front")
        for c in self.server.get_clients().values():
            self._frame_camera(c)

    def set_camera(self, preset: str) -> None:
        """Camera preset of the wing view for every tab: front, top, side, or follow the tip
        (the camera then tracks the right LES tip every frame of the animation)."""
        wv = self.views["wing"]
        pos, look = wv.camera(preset)
        wv.follow_tip = preset == "follow tip"
        self.show_view("Wing")
        for c in list(self.server.get_clients().values()):
            try:
                c.camera.position = pos
                c.camera.look_at = look
            except Exception:  # a tab that left
                pass
        self.set_ui(camera_preset=preset)

    def _frame_camera(self, client: viser.ClientHandle) -> None:
        pos, look = self._view_camera()
        client.camera.position = pos      # viser: set position first, then look_at
        client.camera.look_at = look

    def _view_camera(self) -> tuple[tuple, tuple]:
        if self.view.value == "CCM":
            return (0.07, -0.03, -0.05), (0.0, 0.025, 0.0)
        if self.view.value == "Front":
            return (0.55, -0.3, -0.45), (0.15, 0.15, -0.12)
        return self.views["wing"].camera("3/4")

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
    @contextmanager
    def programmatic(self) -> Iterator[None]:
        """GUI values set inside this block are the program's: panels' update callbacks see
        ``applying`` and ignore them. Per thread (viser runs update callbacks synchronously in
        the setter, so our own sets are recognised; other threads' user edits are not suppressed)."""
        self._tl.depth = getattr(self._tl, "depth", 0) + 1
        try:
            yield
        finally:
            self._tl.depth -= 1

    @property
    def applying(self) -> bool:
        """True inside :meth:`programmatic` on this thread."""
        return getattr(self._tl, "depth", 0) > 0

    def _tell(self, source: str, changed: frozenset) -> None:
        """Call the listeners of every panel but ``source`` with the session and what changed."""
        with self.programmatic():
            for name, fn in list(self._listeners):
                if name != source:
                    fn(self.session, changed)

    def _publish(self, source: str, topic: str, value: Any) -> None:
        self._topics[topic] = value
        for name, t, fn in list(self._subs):
            if t == topic and name != source:
                fn(value)

    def apply_session(self, session: Session) -> None:
        """Show ``session`` in every panel (used at start and when a file is opened)."""
        with self._lock:
            self.session = session
            self._tell("open", SESSION_FIELDS)
            with self.programmatic():
                tab = session.ui.get("tab")
                self.view.value = "Wing" if tab in ("wing", "dsnm") else "Front" if tab == "study" else "CCM"
                self._on_view()
            self._update_status()

    def update_session(self, _source: str = "app", **changes: Any) -> Session:
        """Replace fields of the current session and mark it unsaved; the listeners of the
        other panels hear which fields changed (this is what a panel's ``ctx.change`` does)."""
        with self._lock:
            old = self.session
            self.session = replace(old, **changes)
            self.dirty = True
            self._update_status()
            changed = frozenset(k for k in changes if getattr(old, k) != getattr(self.session, k))
            if changed:
                self._tell(_source, changed)
            return self.session

    def set_ui(self, _source: str = "app", **ui: Any) -> Session:
        with self._lock:
            return self.update_session(_source, ui={**self.session.ui, **ui})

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

    def serve_forever(self, stop: "threading.Event | None" = None) -> None:
        """Serve until ``stop`` is set (a signal handler sets it) or, without one, until Ctrl+C; then stop."""
        try:
            if stop is None:
                while True:
                    time.sleep(3600)
            else:
                while not stop.wait(0.2):
                    pass
        except KeyboardInterrupt:
            pass
        finally:
            self.stop()
