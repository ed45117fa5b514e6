"""``pacact reproduce``: the paper's experiments (Experiments section), one resumable command each.

``reproduce(experiment, budget, out)`` runs (or resumes) one experiment, or ``all`` of them, at the ``tiny``
(tests, seconds), ``cpu`` (2 cores) or ``paper`` (GPU) budget (:mod:`.budgets`). Every stage is skipped when its
output exists; each result JSON records the command, the git commit, the machine, the budget's settings and the
wall time of every stage. ``results_dir`` also receives the small result files (markdown, JSON, PNG).
"""

from __future__ import annotations

from pathlib import Path

from .budgets import BUDGETS, Budget, get_budget
from .stages import copy_results

EXPERIMENTS = ("success", "latency", "data_scaling", "before_after", "ablations", "sparse_reward")


def reproduce(experiment: str, budget: str | Budget, out: str | Path, envs: tuple[str, ...] | None = None,
              results_dir: str | Path | None = None, progress: bool = True) -> list[Path]:
    """Run (or resume) one experiment, or ``"all"``; return the report folders.

    :param experiment: one of :data:`EXPERIMENTS`, or ``"all"``.
    :param budget: ``"tiny"``, ``"cpu"``, ``"paper"`` or a :class:`Budget`.
    :param out: run folder (datasets, checkpoints, runs, reports).
    :param envs: restrict the per-task experiments (success, before/after, data scaling) to these envs.
    :param results_dir: copy each report to ``results_dir/<experiment>/``.
    :param progress: progress bars.
    :raises ValueError: on an unknown experiment, budget or env.
    """
    from . import experiments as ex

    budget = get_budget(budget)
    names = EXPERIMENTS if experiment == "all" else (experiment,)
    if any(name not in EXPERIMENTS for name in names):
        raise ValueError(f"unknown experiment {experiment!r}; known: {[*EXPERIMENTS, 'all']}")

    def chosen(tasks: tuple[str, ...]) -> tuple[str, ...]:
        unknown = set(envs or ()) - set(tasks)
        if unknown and experiment != "all":
            raise ValueError(f"{sorted(unknown)} not among the {budget.name} budget's tasks {list(tasks)}")
        return tuple(t for t in tasks if envs is None or t in envs)

    out = Path(out)
    runs = {
        "success": lambda: ex.success(budget, out, chosen(budget.tasks), progress),
        "latency": lambda: ex.latency(budget, out, progress),
        "data_scaling": lambda: ex.data_scaling(budget, out, chosen(budget.scaling_tasks), progress),
        "before_after": lambda: ex.before_after(budget, out, chosen(budget.tasks), progress),
        "ablations": lambda: ex.ablations(budget, out, progress),
        "sparse_reward": lambda: ex.sparse_reward(budget, out, progress),
    }
    reports = []
    for name in names:
        report = runs[name]()
        if results_dir is not None:
            copy_results(report, Path(results_dir) / name)
        reports.append(report)
    return reports


__all__ = ["BUDGETS", "EXPERIMENTS", "Budget", "get_budget", "reproduce"]
