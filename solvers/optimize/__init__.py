"""Design studies (SPEC §8): NSGA-II on pymoo with the GAIT features of App. B."""
from .archive import read_archive
from .families import FAMILIES, get_family, evaluate_design
from .objectives import ObjectiveSpec, PenaltySpec, compose, penalty
from .spec import StudySpec, load_study, parse_study
from .spread import front_spread, spread_change, spread_converged
from .study import Study, StudyResult, initial_population, run_study_file

__all__ = ["read_archive", "FAMILIES", "get_family", "evaluate_design", "ObjectiveSpec", "PenaltySpec",
           "compose", "penalty", "StudySpec", "load_study", "parse_study", "front_spread", "spread_change",
           "spread_converged", "Study", "StudyResult", "initial_population", "run_study_file"]
