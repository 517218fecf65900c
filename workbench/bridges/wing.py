"""Wing layouts: presets and ``geometry.wing.WingLayout`` dicts of the session."""
from __future__ import annotations

from typing import Optional

from .common import DEFAULT_WING_PRESET, wing_module

def layout_presets() -> tuple[str, ...]:
    m = wing_module()
    return tuple(sorted(m.LAYOUT_PRESETS)) if m is not None else ()


def default_wing_dict() -> Optional[dict]:
    m = wing_module()
    if m is None:
        return None
    return m.layout_preset(DEFAULT_WING_PRESET).to_dict()


def layout_from_dict(d: dict):
    return wing_module().WingLayout.from_dict(d)


def wing_digest(wing: dict) -> str:
    """SHA-256 of a WingLayout dict (canonical JSON): tells whether a stored result is this wing's."""
    import hashlib
    import json
    return hashlib.sha256(json.dumps(wing, sort_keys=True, separators=(",", ":")).encode()).hexdigest()


def wing_with_cj(wing: dict, index: int, joint: dict) -> dict:
    """The WingLayout dict ``wing`` with placement ``index``'s CJ replaced by ``joint``
    (CompliantJoint.to_dict); spar and position kept. Checked by WingLayout (ValueError with the reason)."""
    from geometry.joint import CompliantJoint
    wm = wing_module()
    lay = wm.WingLayout.from_dict(wing)
    if not 0 <= int(index) < len(lay.placements):
        raise ValueError(f"selected CJ = {int(index) + 1} is not a placement of this wing "
                         f"(it has {len(lay.placements)})")
    pl = list(lay.placements)
    p = pl[int(index)]
    pl[int(index)] = wm.CJPlacement(p.spar, p.center_frac, CompliantJoint.from_dict(joint))
    return lay.with_placements(pl).to_dict()
