"""Evaluation sweeps: suites of independent episode jobs on a local pool or Ray, with resume."""

from vls.evaluation.backends import LocalBackend, RayBackend, make_backend
from vls.evaluation.episode import EPISODE_KEYS, error_record, execute_job
from vls.evaluation.jobs import EpisodeJob, make_jobs
from vls.evaluation.report import aggregate, write_results
from vls.evaluation.stats import wilson_interval
from vls.evaluation.suite import SuiteConfig, SuiteTask, load_suite
from vls.evaluation.sweep import run_suite

__all__ = [
    "EPISODE_KEYS", "EpisodeJob", "LocalBackend", "RayBackend", "SuiteConfig", "SuiteTask", "aggregate",
    "error_record", "execute_job", "load_suite", "make_backend", "make_jobs", "run_suite",
    "wilson_interval", "write_results",
]
