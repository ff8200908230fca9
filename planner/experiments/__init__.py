"""The paper's evaluation studies (SPEC §10): study definitions, statistics, a resumable
runner and the figures.  ``run_study`` is the entry point (``robopool experiment``)."""

from .stats import paired_test, proportion, ttest, wilson
from .studies import STUDIES, PlanCost, StudyOptions, run_study, study

__all__ = ["STUDIES", "PlanCost", "StudyOptions", "paired_test", "proportion", "run_study", "study", "ttest", "wilson"]
