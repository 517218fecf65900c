"""Re-export of :mod:`workbench.bridges` (the app's doors to ``geometry`` and ``solvers``, split by
what each bridges) under the old single-module name, so ``from workbench import bridge`` and
``bridge.run_dsnm_job`` keep working. New code imports the ``workbench.bridges.*`` module it needs."""
from __future__ import annotations

from pathlib import Path  # noqa: F401  (tests reach Path through here)

from .bridges.common import (  # noqa: F401
    DEFAULT_DESIGN_PRESET, DEFAULT_WING_PRESET, _module, ccm_module, wing_module, dsnm_module, _as_dict,
    json_copy,
)
from .bridges.ccm import (  # noqa: F401
    _SLIDER_DEFS, _FALLBACK_BOUNDS, _design_sliders, DESIGN_SLIDERS, design_presets, design_from_ui,
    design_to_ui, design_dict, default_design_dict, design_preset_dict, SolidView, build_view, export_design,
    cj_digest, cj_designs, solid_mesh, cj_solids, cj_stresses,
)
from .bridges.wing import (  # noqa: F401
    layout_presets, default_wing_dict, layout_from_dict, wing_digest, wing_with_cj,
)
from .bridges.dsnm import (  # noqa: F401
    run_dsnm_job, wingfe_available, run_wingfe_job, comparison_markdown, Animation, OBJECTIVE_LABELS,
    objectives_markdown, _LINK_COLORS, animation_from_trajectory, load_animation, rest_animation,
    MEMBRANE_POINTS, _cj_placement_order,
)
from .bridges.fe import (  # noqa: F401
    cj_job_available, fe_available, FE_MESHES, _fe_mesh, run_fe_job, cj_from_design_job, cj_job,
)
from .bridges.study import (  # noqa: F401
    optimize_module, study_files, study_doc_with, parse_linear_constraints, linear_constraints_text,
    study_doc_from_form, study_template, run_study_job, StudyState, read_study_state, apof_records,
    study_design_kind, ccm_design_of_record, dsnm_layout_of_record, LoadedStudy, study_history, trial_rows,
    FE_FAMILIES, fe_result_of_record,
)
from .bridges.recordings import (  # noqa: F401
    kinematics_module, recording_files, rig_files, RecordingView, load_recording_view, run_fit_job,
    fit_overlay, diagnosis_candidates, run_diagnosis_job,
)
from .bridges.insight import (  # noqa: F401
    forests_job, _family_outputs, sensitivity_steps, sensitivity_job,
)
