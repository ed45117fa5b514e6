"""The zoo files shipped with the package (the repository's ``zoo_configs/``), found by name."""

from __future__ import annotations

import importlib.resources
from pathlib import Path


def packaged_config(name: str) -> Path:
    """A zoo file shipped with the package (the repository's ``zoo_configs/<name>``), e.g. ``pac_ppo_cpu.yml``.

    :raises FileNotFoundError: naming the shipped files when there is no ``name`` among them.
    """
    try:
        folder = importlib.resources.files("pacact_sb3.zoo_configs")  # installed (wheel or editable)
    except ModuleNotFoundError:  # a source checkout on sys.path, not installed: the repository's folder
        folder = Path(__file__).resolve().parent.parent / "zoo_configs"
    path = Path(str(folder / name))
    if not path.is_file():
        shipped = sorted(item.name for item in folder.iterdir() if item.name.endswith(".yml"))
        raise FileNotFoundError(f"no zoo file {name!r} in the package (it ships {shipped})")
    return path


def resolve_config(path: str | Path) -> Path:
    """``path`` itself when it exists, else the shipped file of that name when ``path`` is a bare name or
    ``zoo_configs/<name>`` (so ``-conf zoo_configs/pac_ppo_cpu.yml`` also works outside the repository)."""
    path = Path(path)
    if path.exists() or path.parent not in (Path("."), Path("zoo_configs")):
        return path
    try:
        return packaged_config(path.name)
    except FileNotFoundError:
        return path
