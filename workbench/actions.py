"""Session actions more than one panel offers, written once against the panel context
(:class:`workbench.app.PanelContext`), so panels share them without calling each other."""
from __future__ import annotations

from typing import TYPE_CHECKING, Callable, Optional

from .bridges import fe as fe_bridge
from .bridges import wing as wing_bridge

if TYPE_CHECKING:  # pragma: no cover
    from .app import PanelContext
    from .jobs import Job


def make_compliant_joint(ctx: "PanelContext", mesh: str = "default", steps: int = 10,
                         on_result: Optional[Callable[[dict], None]] = None,
                         on_error: Optional[Callable[["Job"], None]] = None) -> Optional["Job"]:
    """"Make compliant joint": the CCM FE of the session's design (``bridges.fe.cj_job``: bending ±,
    twist, sweep → ``solvers.fe.cj``) as a job; its CJ replaces the session's selected placement
    (``ui.selected_cj``) in the session's wing, and the session records the design it came from
    (``ui.cj_designs``) so the wing draws that CJ as the design's solid. ``on_result(result)`` runs after the wing changed,
    ``on_error(job)`` when the job did not finish. Returns the job, or None (notified) when there is
    no FE in this build, no design or no CJ to replace."""
    if not fe_bridge.cj_job_available():
        ctx.notify("Not available yet", "turning the designer's CCM into a CJ needs the FE solver "
                   "(solvers.fe), which is not in this build", color="yellow")
        return None
    s = ctx.session
    i = int(s.ui.get("selected_cj", 0))
    placements = (s.wing or {}).get("placements") or []
    if s.design is None or not placements:
        ctx.notify("Nothing to replace", "select a CJ and design a CCM first", color="yellow")
        return None
    design = s.design

    def done(job: "Job") -> None:
        if job.state.value != "done":
            if on_error is not None:
                on_error(job)
            return
        res = job.result
        try:
            wing = wing_bridge.wing_with_cj(ctx.session.wing, i, res["joint"])
        except ValueError as e:
            ctx.notify("Placement refused", str(e), color="red", seconds=8.0)
            return
        from .bridges.ccm import cj_digest
        cjd = {**(ctx.session.ui.get("cj_designs") or {}), cj_digest(res["joint"]): design}
        ctx.change(wing=wing, presets={**ctx.session.presets, "wing": None}, ui={**ctx.session.ui, "cj_designs": cjd})
        if on_result is not None:
            on_result(res)

    return ctx.submit(fe_bridge.cj_job, design, mesh, int(steps), name="CJ from the designer's CCM (FE)",
                      on_done=done)
