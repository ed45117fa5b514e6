"""rl-baselines3-zoo hyperparameter files for PAC-ACT, checked, then read by rl-zoo3's own ExperimentManager.

One section per env id, with the zoo's keys (``n_timesteps``, ``n_envs``, ``policy``, ``policy_kwargs`` as a
Python-dict string or a mapping, ``env_wrapper`` as ``module.Class`` / ``{module.Class: kwargs}`` / a list of
those, ``env_kwargs``, schedules such as ``lin_1e-6``) and otherwise the algorithm's own constructor arguments.
:func:`build_run` first checks the section (each problem named by file, section and key, before any env or
model exists: unknown keys, types, schedules other than ``lin_``, keys ``pacact train`` sets itself or does not
support), then hands it to rl-zoo3's ``ExperimentManager.read_hyperparameters`` and ``_preprocess_hyperparams``
(the ``pac_ppo`` one of :mod:`pacact_sb3.zoo_train`), so that ``pacact train`` and ``python -m
pacact_sb3.zoo_train`` read a file the same way: rl-zoo3's.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import yaml
from stable_baselines3 import PPO

from .configs import resolve_config

ZOO_KEYS = {"n_timesteps", "n_envs", "policy", "policy_kwargs", "env_wrapper", "env_kwargs", "normalize",
            "callback", "frame_stack", "vec_env_wrapper", "monitor_kwargs"}
SCHEDULE_KEYS = ("learning_rate", "clip_range", "clip_range_vf")
POSITIVE_INT_KEYS = ("n_timesteps", "n_envs", "n_steps", "batch_size", "n_epochs")
NUMBER_KEYS = ("gamma", "gae_lambda", "ent_coef", "vf_coef", "max_grad_norm", "beta1", "beta2")
OPTIONAL_NUMBER_KEYS = ("target_kl", "critic_max_grad_norm")  # a number or None (null)
UNIT_INTERVAL_KEYS = ("gamma", "gae_lambda")
# train() sets these itself from its own arguments: a YAML value would collide with them.
RESERVED_KEYS = {"seed": "set the seed with `pacact train --seed` (train's seed argument), not in the YAML",
                 "device": "set the device with `pacact train --device`, not in the YAML",
                 "tensorboard_log": "train() logs to <run folder>/tb; it is not a YAML key",
                 "verbose": "train() sets verbose itself; it is not a YAML key"}


class ZooConfigError(ValueError):
    """A hyperparameter file problem, naming the file, the env section and the key."""

    def __init__(self, path: str | Path, section: str | None, key: str | None, problem: str) -> None:
        self.path, self.section, self.key, self.problem = path, section, key, problem
        where = f"{path}" + (f" [{section}]" if section else "") + (f" key '{key}'" if key else "")
        super().__init__(f"{where}: {problem}")

    def __reduce__(self):
        # Rebuilt from the constructor's own arguments, so that it survives pickling (process pools).
        return type(self), (self.path, self.section, self.key, self.problem)


@dataclass
class ZooRun:
    """A zoo section turned into what a training run needs."""

    env_id: str
    n_timesteps: int
    n_envs: int
    policy: str
    algo_kwargs: dict[str, Any]
    policy_kwargs: dict[str, Any]
    env_kwargs: dict[str, Any]
    env_wrapper: Callable[[gym.Env], gym.Env] | None
    wrapper_specs: list[tuple[str, dict]] = field(default_factory=list)
    raw: dict[str, Any] = field(default_factory=dict)


def parse_value(text: str) -> Any:
    """A ``-params key:value`` value, evaluated like rl-zoo3's StoreDict (Python literals, dict(...))."""
    try:
        return eval(text, {"dict": dict, "list": list, "tuple": tuple})  # noqa: S307 (zoo semantics)
    except Exception:
        return text  # plain strings, e.g. schedules such as lin_1e-6


def parse_overrides(items: list[str] | None) -> dict[str, Any]:
    overrides = {}
    for item in items or []:
        key, sep, value = item.partition(":")
        if not sep:
            raise ValueError(f"-params expects key:value, got {item!r}")
        overrides[key] = parse_value(value)
    return overrides


def algo_parameters(algo_cls: type = PPO) -> set[str]:
    names = set()
    for cls in inspect.getmro(algo_cls):
        if "__init__" in vars(cls):
            names |= set(inspect.signature(cls.__init__).parameters) - {"self", "args", "kwargs", "policy", "env"}
    return names


def read_section(path: str | Path, env_id: str, overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    path = resolve_config(path)
    if not path.exists():
        raise ZooConfigError(path, None, None, "file not found")
    try:
        sections = yaml.safe_load(path.read_text())
    except yaml.YAMLError as err:
        raise ZooConfigError(path, None, None, f"invalid YAML: {err}") from err
    if not isinstance(sections, dict) or env_id not in sections:
        known = sorted(sections) if isinstance(sections, dict) else []
        raise ZooConfigError(path, env_id, None, f"no section for this env id (sections: {known})")
    if not isinstance(sections[env_id], dict):
        raise ZooConfigError(path, env_id, None, f"expected a mapping of keys, got {sections[env_id]!r}")
    return {**sections[env_id], **(overrides or {})}


def build_run(path: str | Path, env_id: str, overrides: dict[str, Any] | None = None,
              algo_cls: type = PPO) -> ZooRun:
    """Read and preprocess one env section of a zoo file (schedules, policy_kwargs, wrappers)."""
    hyper = read_section(path, env_id, overrides)
    known = (ZOO_KEYS | algo_parameters(algo_cls)) - set(RESERVED_KEYS)
    for key in hyper:
        source = "-params" if key in (overrides or {}) else path  # where the bad value was written
        if key in RESERVED_KEYS:
            raise ZooConfigError(source, env_id, key, RESERVED_KEYS[key])
        if key not in known:
            raise ZooConfigError(source, env_id, key, f"unknown key (known: {sorted(known)})")
        problem = _type_problem(key, hyper[key])
        if problem:
            raise ZooConfigError(source, env_id, key, problem)
    if "n_timesteps" not in hyper:
        raise ZooConfigError(path, env_id, "n_timesteps", "missing")
    if hyper.get("normalize"):
        raise ZooConfigError(path, env_id, "normalize", "VecNormalize is not supported: ACT normalises its inputs")
    for key in ("frame_stack", "vec_env_wrapper", "callback"):
        if key in hyper:
            raise ZooConfigError(path, env_id, key, "not supported by pacact train")

    for key in SCHEDULE_KEYS:
        if isinstance(hyper.get(key), str):
            source = "-params" if key in (overrides or {}) else path
            _check_schedule(source, env_id, key, hyper[key])
    for key in ("policy_kwargs", "env_kwargs"):
        _mapping(path, env_id, key, hyper.get(key, {}))
    wrapper_specs = _wrapper_specs(path, env_id, hyper.get("env_wrapper"))
    n_timesteps = int(float(hyper["n_timesteps"]))  # types checked above (the zoo writes 1e4)

    # Checked: now rl-zoo3's ExperimentManager reads and preprocesses the section (schedules, policy_kwargs,
    # env_wrapper), exactly as `python -m pacact_sb3.zoo_train` does.
    processed, env_wrapper, env_kwargs = _rl_zoo3_section(
        path, env_id, {**(overrides or {}), "n_timesteps": n_timesteps}, wrapper_specs)
    return ZooRun(
        env_id=env_id,
        n_timesteps=n_timesteps,
        n_envs=int(hyper.get("n_envs", 1)),
        policy=processed.pop("policy", "ACTPolicy"),
        algo_kwargs=processed,  # after the pops above: the algorithm's own arguments
        policy_kwargs=dict(processed.pop("policy_kwargs", None) or {}),
        env_kwargs=dict(env_kwargs),
        env_wrapper=env_wrapper,
        wrapper_specs=wrapper_specs,
        raw=hyper,
    )


def _rl_zoo3_section(path: str | Path, env_id: str, overrides: dict[str, Any],
                     wrapper_specs: list[tuple[str, dict]]) -> tuple[dict[str, Any], Callable | None, dict]:
    """rl-zoo3's reading of one section: the algorithm's keyword arguments (with ``policy`` and
    ``policy_kwargs``), the env wrapper and the env kwargs.

    :raises ZooConfigError: when an ``env_wrapper`` cannot be imported.
    """
    import argparse
    import contextlib
    import io
    import tempfile

    from rl_zoo3.utils import get_wrapper_class

    from .zoo_train import ALGO, register

    try:  # rl-zoo3 imports the wrappers while preprocessing; name the key when one is missing
        get_wrapper_class({"env_wrapper": [{name: kwargs} for name, kwargs in wrapper_specs]})
    except (ImportError, AttributeError, ValueError) as err:
        raise ZooConfigError(path, env_id, "env_wrapper", f"cannot import: {err}") from err
    with tempfile.TemporaryDirectory() as folder, contextlib.redirect_stdout(io.StringIO()):  # it prints the section
        manager = register()(argparse.Namespace(), ALGO, env_id, folder, hyperparams=dict(overrides),
                             config=str(resolve_config(path)), verbose=0)
        hyperparams, _ = manager.read_hyperparameters()
        processed, env_wrapper, _, _ = manager._preprocess_hyperparams(hyperparams)
    return processed, env_wrapper, manager.env_kwargs


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _type_problem(key: str, value: Any) -> str | None:
    """What is wrong with the value of a key whose type is known (None when nothing is)."""
    if key in POSITIVE_INT_KEYS:
        number = value
        if key == "n_timesteps" and isinstance(value, str):  # the zoo writes 1e4 (YAML reads that as a string)
            try:
                number = float(value)
            except ValueError:
                number = value
        if not (_is_number(number) and float(number).is_integer() and number >= 1):
            return f"expected a positive integer, got {value!r}"
    elif key in NUMBER_KEYS or key in OPTIONAL_NUMBER_KEYS:
        if not (_is_number(value) or (value is None and key in OPTIONAL_NUMBER_KEYS)):
            return f"expected a number{' or null' if key in OPTIONAL_NUMBER_KEYS else ''}, got {value!r}"
        if key in UNIT_INTERVAL_KEYS and not 0.0 <= value <= 1.0:
            return f"expected a number in [0, 1], got {value!r}"
    elif key in SCHEDULE_KEYS and not (_is_number(value) or isinstance(value, str)
                                       or (value is None and key == "clip_range_vf")):
        return f"expected a number or a schedule lin_<value>, got {value!r}"
    return None


def _check_schedule(path, env_id, key, value: str) -> None:
    """rl-zoo3 schedules are ``lin_<x>`` (linear from x to 0 over training); it would read any ``<name>_<x>`` as
    linear, so other names are refused here."""
    kind, _, initial = value.partition("_")
    if kind != "lin":
        raise ZooConfigError(path, env_id, key, f"unknown schedule {value!r} (use lin_<value> or a number)")
    try:
        float(initial)
    except ValueError as err:
        raise ZooConfigError(path, env_id, key, f"bad schedule value {value!r}") from err


def _mapping(path, env_id, key, value) -> dict:
    if isinstance(value, str):
        try:
            value = eval(value, {"dict": dict, "list": list, "tuple": tuple})  # noqa: S307 (zoo semantics)
        except Exception as err:
            raise ZooConfigError(path, env_id, key, f"cannot evaluate {value!r}: {err}") from err
    if not isinstance(value, dict):
        raise ZooConfigError(path, env_id, key, f"expected a mapping, got {type(value).__name__}")
    return dict(value)


def _wrapper_specs(path, env_id, value) -> list[tuple[str, dict]]:
    if value is None:
        return []
    specs = []
    for item in value if isinstance(value, list) else [value]:
        if isinstance(item, str):
            specs.append((item, {}))
        elif isinstance(item, dict) and len(item) == 1:
            name, kwargs = next(iter(item.items()))
            specs.append((name, dict(kwargs or {})))
        else:
            expected = "'module.Class' or {module.Class: kwargs}"
            raise ZooConfigError(path, env_id, "env_wrapper", f"expected {expected}, got {item!r}")
    return specs
