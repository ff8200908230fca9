"""The paper's evaluation studies (SPEC §10): study definitions, statistics, a resumable
runner and the figures.  ``run_study`` is the entry point (``robopool experiment``).
Beside them: games with online adaptation (``adaptation``) and synthetic players and data
with known parameters for testing the fits (``synthetic_humans``).  The top of the
planner: it may import anything in it."""

from planner.experiments.options import PlanCost, StudyOptions
from planner.experiments.stats import paired_test, proportion, ttest, wilson
from planner.experiments.studies import STUDIES, run_study, study

__all__ = ["STUDIES", "PlanCost", "StudyOptions", "paired_test", "proportion", "run_study", "study", "ttest", "wilson"]
