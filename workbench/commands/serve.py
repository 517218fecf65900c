"""``workbench serve [SESSION] [--host 127.0.0.1] [--port 8080]``: start the browser workbench.

Listens on 127.0.0.1 by default (local only; the share tunnel is off), prints the
URL and serves until interrupted. SESSION's folder becomes the sessions folder.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from solvers.progress import Progress


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("session", nargs="?", default=None, help="session file to open (e.g. sessions/ga10-41-wing.json)")
    parser.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1: this machine only)")
    parser.add_argument("--port", type=int, default=8080, help="port (default 8080)")
    parser.add_argument("--sessions-dir", default=None,
                        help="sessions folder (default: the SESSION's folder, else ./sessions)")


def run(args: argparse.Namespace, progress: Progress) -> dict | None:
    if not 0 < args.port < 65536:
        raise ValueError(f"--port = {args.port} is outside the allowed range [1, 65535]")
    if args.session is not None and not Path(args.session).is_file():
        raise ValueError(f"session file {args.session!r} does not exist")
    import contextlib
    import signal
    import threading

    from ..app import WorkbenchApp  # viser is imported only here

    stop = threading.Event()

    def _terminate(signum, frame):  # SIGTERM / SIGINT: stop cleanly, whenever it arrives
        # (it used to raise KeyboardInterrupt, which escaped when the signal came between the "serving at"
        # line and the wait of serve_forever: exit code 1 instead of a clean stop)
        stop.set()
    out = sys.stdout
    with contextlib.redirect_stdout(sys.stderr):  # viser's messages must not mix with --json output
        app = WorkbenchApp(args.session, host=args.host, port=args.port, sessions_dir=args.sessions_dir)
        signal.signal(signal.SIGTERM, _terminate)
        signal.signal(signal.SIGINT, _terminate)
        print(f"CCM workbench serving at {app.url}  (Ctrl+C to stop)", file=sys.stderr, flush=True)
        if not args.json:
            print(app.url, file=out, flush=True)
        app.serve_forever(stop)
    return {"url": app.url, "stopped": True}
