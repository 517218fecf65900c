"""FE tab (issue 10), headless: the drawn solid is the FE mesh moved by the FE displacement,
coloured by its nodal von Mises stress, and the panel reports the FE's peak against the cutoff."""
from __future__ import annotations

import numpy as np
import pytest

from _apputil import copy_examples, free_port
from workbench import bridge
from workbench.panels.fe import YIELD_CUTOFF_PA, stress_colors


def test_stress_colors_scale():
    c = stress_colors(np.array([0.0, 0.5, 1.0, 2.0]), 1.0)
    assert tuple(c[0]) == (40, 60, 200) and tuple(c[2]) == (220, 30, 30) and tuple(c[3]) == (220, 30, 30)
    assert c.dtype == np.uint8


@pytest.mark.slow
@pytest.mark.skipif(not bridge.fe_available() or bridge.ccm_module() is None, reason="needs solvers.fe, geometry")
def test_fe_panel_shows_deformed_stress_solid(tmp_path):
    from workbench.app import WorkbenchApp
    folder = copy_examples(tmp_path)
    app = WorkbenchApp(folder / "ga10-41-wing.json", port=free_port(), autosave=False)
    try:
        f = app.fe
        f.mesh.value, f.steps.value, f.case.value = "coarse", 4, "upstroke"
        f.run().wait(3000)
        from _apputil import wait_until
        wait_until(lambda: f._plot is not None and f._mesh_h is not None, "the FE result drawn")
        r = f.result
        fld = r["fields"]["upstroke"]
        f.scale.value = 1.0
        f._draw()
        pts = r["points_m"] + fld["displacement_m"]
        # the FE moved the tip: the drawn solid is not the undeformed one
        assert np.max(np.linalg.norm(fld["displacement_m"], axis=1)) > 1e-5
        assert np.allclose(f.drawn_vertices_m, pts)
        peak = r["cases"]["upstroke"]["peak_von_mises_pa"]
        assert 0 < peak and f"{peak / 1e6:.1f} MPa ({100 * peak / YIELD_CUTOFF_PA:.0f} % of the cutoff)" in f.md.content
        # the hottest node is red, the coolest bluest (colour follows the FE's stress)
        col = f.drawn_colors
        assert tuple(col[np.argmax(fld["nodal_von_mises_pa"])]) == (220, 30, 30)
        assert r["faces"].max() < len(r["points_m"]) and r["faces"].shape[1] == 3
    finally:
        app.stop()
