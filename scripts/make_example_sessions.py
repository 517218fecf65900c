"""Regenerate the example sessions in sessions/ from the project's presets.

    python scripts/make_example_sessions.py

ga10-41-wing.json   the Ch. 4 wing with the GA10-41 CJ on the LES (README run command)
fscm474a-design.json the FSCM474A CCM in the designer (Ch. 5), GA10-41 wing alongside
benchtop-csa40.json  the benchtop rig of §3.6 with the CSA CJ at 40 % (clamped, LES only)
"""
from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from workbench import bridge  # noqa: E402
from workbench.session import Session, SessionStore  # noqa: E402


def _design(name: str):
    m = bridge.ccm_module()
    return None if m is None else m.design_preset(name).to_dict()


def main() -> None:
    wm = bridge.wing_module()
    store = SessionStore(ROOT / "sessions")
    examples = {
        "ga10-41-wing.json": Session(
            name="GA10-41 wing", description="Ornithopter wing of Ch. 4 with the GA10-41 compliant joint on the "
            "leading-edge spar (lL 42 %), clamped body, 4.3 Hz sinusoidal driver.",
            design=_design("fscm474a"), wing=wm.layout_preset("ga10-41").to_dict(),
            presets={"design": "fscm474a" if _design("fscm474a") else None, "wing": "ga10-41"},
            dsnm={"cycles": 6}, ui={"tab": "wing", "camera": None, "playback_speed": 0.1, "loop": True}),
        "fscm474a-design.json": Session(
            name="FSCM474A design", description="The FSCM474A CCM of Ch. 5 (φc 66°, φj 105°, ϑa 120°, "
            "Rc 3.6 mm, Rt 3.6 mm) in the designer.",
            design=_design("fscm474a"), wing=wm.layout_preset("ga10-41").to_dict(),
            presets={"design": "fscm474a" if _design("fscm474a") else None, "wing": "ga10-41"},
            dsnm={"cycles": 6}, ui={"tab": "designer", "camera": None, "playback_speed": 0.1, "loop": True}),
        "benchtop-csa40.json": Session(
            name="Benchtop CSA-40", description="Benchtop rig of §3.6: body clamped, LES only, the CSA compliant "
            "joint at 40 % of the spar.",
            design=_design("btscm456a"), wing=wm.layout_preset("csa-40").to_dict(),
            presets={"design": "btscm456a" if _design("btscm456a") else None, "wing": "csa-40"},
            dsnm={"cycles": 6}, ui={"tab": "wing", "camera": None, "playback_speed": 0.1, "loop": True}),
    }
    for name, s in examples.items():
        print(store.save_as(s, name))


if __name__ == "__main__":
    main()
