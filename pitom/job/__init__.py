"""The job behind ``pitom run``: a program through motion, pre-filter, controller and elastic plant
(:mod:`pitom.job.pipeline`), with the schemes of Table 5.3 (:mod:`pitom.job.schemes`) and the JSON
record of a run (:mod:`pitom.job.record`). Sits with ``studies/`` below ``analysis/``; the figures
and the HTML report are drawn by :mod:`pitom.report.run_report`."""

from .pipeline import METRICS, CaseRun, JobResult, RunOptions, SpeedRun, plan_job, run_job, simulated_time
from .schemes import SCHEMES, Scheme, windows_for

__all__ = ["METRICS", "SCHEMES", "CaseRun", "JobResult", "RunOptions", "Scheme", "SpeedRun", "plan_job",
           "run_job", "simulated_time", "windows_for"]
