"""Resumable stages and result files of ``pacact reproduce``."""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path
from typing import Any

from ..stage_clock import StageClock
from .budgets import Budget


class Stages:
    """Named stages of one experiment, each skipped when its outputs exist; wall times in ``timings.json``.

    A stage's work writes its outputs last (checkpoints and datasets through a temporary folder), so an
    interrupted stage reruns and a finished one is never redone; its wall time counts every attempt
    (:class:`~pacact_sb3.stage_clock.StageClock`).

    :param out: the experiment's folder.
    :param tag: printed before each stage's line.
    """

    def __init__(self, out: Path, tag: str) -> None:
        self.out, self.tag = out, tag
        out.mkdir(parents=True, exist_ok=True)
        self.clock = StageClock(out / "timings.json")

    @property
    def seconds(self) -> dict[str, float]:
        """Wall time per stage (seconds, all attempts)."""
        return self.clock.seconds

    def run(self, name: str, outputs: Path | list[Path], work: Callable[[], Any]) -> None:
        """Run ``work`` unless every path of ``outputs`` exists.

        :param name: stage name (the key of its wall time).
        :param outputs: what the stage writes.
        :param work: the stage.
        """
        outputs = [outputs] if isinstance(outputs, Path) else outputs
        if all(path.exists() for path in outputs):
            print(f"[{self.tag}] {name}: already done, skipped")
            return
        print(f"[{self.tag}] {name} ...")
        print(f"[{self.tag}] {name}: {self.clock.run(name, work):.0f} s")


def write_result(path: Path, payload: dict, budget: Budget, stages: Stages,
                 upstream: dict[str, float] | None = None,
                 upstream_commits: dict[str, str | None] | None = None) -> Path:
    """Write a result JSON with how it was made: command, git commit, machine, date, the budget's settings, the
    wall time of every stage behind it and the commit it finished under (``upstream``, ``upstream_commits``: stages
    timed elsewhere, e.g. a task's demo run)."""
    from ..evaluation.report import provenance

    seconds = {**(upstream or {}), **stages.seconds}
    payload = {**payload, "budget": budget.name, "budget_settings": asdict(budget),
               "stage_seconds": seconds, "wall_seconds": round(sum(seconds.values()), 1),
               "stage_commits": {**(upstream_commits or {}), **stages.clock.commits}, **provenance()}
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(payload, indent=2, default=str))
    return path


def atomic_dir(final: Path, make: Callable[[Path], Any]) -> None:
    """Run ``make(tmp)`` on a temporary sibling of ``final`` and rename it to ``final`` once complete."""
    tmp = final.with_name(f".{final.name}.tmp")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.parent.mkdir(parents=True, exist_ok=True)
    make(tmp)
    tmp.rename(final)


def copy_results(src: Path, target: Path) -> None:
    """Copy the small result files (markdown, JSON, PNG) of ``src`` to ``target``, keeping sub-folders."""
    for path in src.rglob("*"):
        if path.is_file() and path.suffix in (".md", ".json", ".png"):
            dest = target / path.relative_to(src)
            dest.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(path, dest)
