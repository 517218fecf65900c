"""Helpers shared by the app and browser tests (not a test module)."""
from __future__ import annotations

import shutil
import socket
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ARTIFACTS = ROOT / "tests" / "artifacts"
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-quic"]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def copy_examples(dst: Path, extra: tuple = ()) -> Path:
    """The example session/rig/study JSON files into ``dst``, plus the named ``extra`` files of sessions/
    (recordings)."""
    dst.mkdir(parents=True, exist_ok=True)
    for p in (ROOT / "sessions").glob("*.json"):
        shutil.copy(p, dst / p.name)
    for name in extra:
        shutil.copy(ROOT / "sessions" / name, dst / name)
    return dst


def wait_until(cond, what: str, timeout: float = 120.0, every: float = 0.05):
    """Poll ``cond()`` until truthy (a hang guard, not a speed assertion)."""
    t0 = time.monotonic()
    while True:
        v = cond()
        if v:
            return v
        if time.monotonic() - t0 > timeout:
            raise AssertionError(f"timed out waiting for: {what}")
        time.sleep(every)


#: the concealed camera yaw of the GUI diagnosis tests (rad, 1.2°)
YAW_RAD = 0.020943951023931952


def write_yawed_case(folder: Path, *, n_cycles: int = 6, solid: bool = False) -> tuple[str, str]:
    """Write an ``n_cycles`` synthetic benchtop recording with a concealed camera yaw of 1.2° and its rig
    into ``folder`` (solvers.identify.cases); ``solid``: the rig's spar has no CCM (its diagnosis
    is quick: about 25 s CPU for 3 cycles and one candidate, against > 900 s on the CCM rig);
    returns (recording name, rig name)."""
    from solvers.identify.cases import make_case
    from solvers.kinematics import write_c3d, write_rig

    case = make_case("gui", {"camera_yaw_rad": YAW_RAD}, {}, n_cycles=n_cycles, seed=14, dropout=0.02, solid=solid)
    write_c3d(case.recording, folder / "yawed.c3d")
    write_rig(case.rig, folder / "yawed-rig.json")
    return "yawed.c3d", "yawed-rig.json"


def open_app(session_path: Path):
    """A WorkbenchApp on ``session_path`` (a copy made by :func:`copy_examples`) on a free local
    port, autosave off; the caller stops it."""
    from workbench.app import WorkbenchApp

    return WorkbenchApp(session_path, port=free_port(), autosave=False)
