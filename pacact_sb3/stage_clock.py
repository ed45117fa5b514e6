"""Wall times of named stages, kept in a JSON file over interrupted and resumed runs (``pacact demo`` and
``pacact reproduce``)."""

from __future__ import annotations

import fcntl
import functools
import json
import os
import tempfile
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

INTERRUPTED = "(interrupted)"


@functools.cache
def code_commit() -> str | None:
    """The git commit of the code this process runs, read once, when its first clock is made (the checkout may move
    on while a long run goes)."""
    from .evaluation.report import git_commit

    return git_commit()


class StageClock:
    """Times stages into ``path`` (``{stage: seconds}``) and records the commit of the code each finished under
    (:func:`code_commit`, in ``<path stem>_commits.json`` beside it: a run resumed over sessions may span several).

    A running stage's time so far is saved every ``interval`` seconds as ``"<stage> (interrupted)"``, so a run
    killed mid-stage (a session's end) keeps it; the attempt that finishes the stage adds it to its own, and the
    stage's entry is then the wall time of all its attempts. The files are replaced atomically, never left half
    written, and each write changes only this clock's entry under a file lock: processes that time other stages
    into the same file (two ``pacact reproduce --env`` runs of one folder) keep each other's.

    :param path: the JSON file (read if it exists).
    :param interval: seconds between saves of a running stage's time.
    """

    def __init__(self, path: Path, interval: float = 60.0) -> None:
        self.path, self.interval = path, interval
        self.commits_path = path.with_name(f"{path.stem}_commits.json")
        self.seconds: dict[str, float] = _read(path)
        self.commits: dict[str, str | None] = _read(self.commits_path)
        self._lock = threading.Lock()
        code_commit()  # this process's code, before the checkout can change under a long run

    def run(self, name: str, work: Callable[[], Any]) -> float:
        """Run ``work`` and return the stage's wall time over all its attempts (seconds)."""
        key = f"{name} {INTERRUPTED}"
        carried = self.seconds.pop(key, 0.0)
        start = time.perf_counter()
        elapsed = lambda: round(carried + time.perf_counter() - start, 1)  # noqa: E731
        stop = threading.Event()

        def save_running() -> None:
            while not stop.wait(self.interval):
                self._save(key, elapsed())

        saver = threading.Thread(target=save_running, daemon=True)
        saver.start()
        try:
            work()
        except BaseException:
            self._save(key, elapsed())
            raise
        finally:
            stop.set()
            saver.join()
        self._save(name, elapsed(), drop=key)
        self.commits = _update(self.commits_path, {name: code_commit()})
        return self.seconds[name]

    def _save(self, key: str, seconds: float, drop: str | None = None) -> None:
        with self._lock:
            self.seconds = _update(self.path, {key: seconds}, drop)


def _read(path: Path) -> dict:
    return json.loads(path.read_text()) if path.exists() else {}


def _update(path: Path, changes: dict, drop: str | None = None) -> dict:
    """Set ``changes`` (and remove ``drop``) in the JSON file ``path`` under an exclusive lock; return its content."""
    with open(path.with_name(f".{path.name}.lock"), "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        data = _read(path)
        data.pop(drop, None)
        data.update(changes)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
        with os.fdopen(fd, "w") as f:
            f.write(json.dumps(data, indent=2))
        os.replace(tmp, path)
    return data
