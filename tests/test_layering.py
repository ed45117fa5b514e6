"""Import arrows point one way: envs never import the library, the algorithm core never imports evaluation or the
applications, and no two modules import each other (function-level imports included)."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
# The algorithm and what it is built on; evaluation may import these, not the reverse.
CORE = ("buffers", "configs", "deploy", "diffusion", "distributions", "lerobot_bridge", "metrics", "networks",
        "pac_ppo", "policies", "pretrain", "wrappers")
ABOVE_CORE = ("pacact_sb3.evaluation", "pacact_sb3.train", "pacact_sb3.zoo", "pacact_sb3.zoo_train",
              "pacact_sb3.demo", "pacact_sb3.cli", "pacact_sb3.reproduce")


def _modules() -> dict[str, Path]:
    found = {}
    for root, package in ((REPO, "pacact_sb3"), (REPO / "envs", "pacact_envs")):
        for path in (root / package).rglob("*.py"):
            name = ".".join(path.relative_to(root).with_suffix("").parts).removesuffix(".__init__")
            found[name] = path
    return found


MODULES = _modules()


def _imports(name: str) -> set[str]:
    """The project modules ``name`` imports, anywhere in its file."""
    path = MODULES[name]
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    targets = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            candidates = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parent = ".".join(package.split(".")[: len(package.split(".")) - node.level + 1])
                base = f"{parent}.{base}" if base else parent
            candidates = [base, *(f"{base}.{alias.name}" for alias in node.names)]
        else:
            continue
        for candidate in candidates:
            while candidate not in MODULES and "." in candidate:
                candidate = candidate.rpartition(".")[0]
            if candidate in MODULES and candidate != name:
                targets.add(candidate)
    return targets


GRAPH = {name: _imports(name) for name in MODULES}


def test_envs_never_import_the_library():
    upward = {name: sorted(t for t in targets if t.startswith("pacact_sb3"))
              for name, targets in GRAPH.items() if name.startswith("pacact_envs")}
    assert not any(upward.values()), upward


@pytest.mark.parametrize("core", CORE)
def test_core_never_imports_evaluation_or_applications(core):
    name = f"pacact_sb3.{core}"
    assert not [t for t in GRAPH[name] if t.startswith(ABOVE_CORE)]


def test_no_import_cycles():
    done: set[str] = set()

    def visit(name: str, path: list[str]) -> None:
        if name in path:
            raise AssertionError(f"import cycle: {' -> '.join([*path[path.index(name):], name])}")
        if name in done:
            return
        for target in GRAPH[name]:
            visit(target, [*path, name])
        done.add(name)

    for name in GRAPH:
        visit(name, [])
