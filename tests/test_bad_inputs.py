"""Bad input, refused early and clearly (issue 15, items 6-12): one-line CLI errors, checks before the work,
messages that name the problem, nothing accepted silently, exceptions that survive pickling, a clean exit, and a
wheel that works outside the repository. Each test also checks that nothing saved was lost or changed."""

import json
import os
import pickle
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pacact_envs  # noqa: F401  (registers the env ids)
import pytest
import torch
from tiny_act import STATE_ONLY, make_tiny_checkpoint

from pacact_sb3 import ChunkStepWrapper
from pacact_sb3.cli import UsageError, main
from pacact_sb3.zoo import ZooConfigError, build_run

torch.set_num_threads(1)
ENV_ID = "MetalTouch-Contour-v0"
REPO = Path(__file__).resolve().parents[1]
TINY = dict(n_envs=1, n_steps=8)


def snapshot(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` with its bytes: compared before and after a refused command."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def cli_error(capsys, argv: list[str], status: int = 2) -> str:
    """Run ``pacact argv``, expect exit ``status`` and one error line on stderr; return that line."""
    capsys.readouterr()
    assert main(argv) == status
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert err.startswith(f"pacact {argv[0]}: error: "), err
    return err


@pytest.fixture(scope="module")
def dataset(tmp_path_factory, offline):
    root = tmp_path_factory.mktemp("data") / "dataset"
    assert main(["collect", "--env", ENV_ID, "--episodes", "1", "--root", str(root), "--cameras",
                 "--environment-state"]) == 0
    return root


# ------------------------------------------------------------------------------------- 6: the wheel
def test_wheel_holds_every_package_and_the_zoo_files_and_runs_outside_the_repository(tmp_path, offline):
    source = tmp_path / "src"  # a copy: building writes build/ and *.egg-info beside setup.cfg
    source.mkdir()
    for name in ("setup.cfg", "pyproject.toml", "README.md"):
        shutil.copy2(REPO / name, source / name)
    for name in ("pacact_sb3", "envs", "zoo_configs"):
        shutil.copytree(REPO / name, source / name, ignore=shutil.ignore_patterns("__pycache__"))
    wheels = tmp_path / "wheels"
    pip = [sys.executable, "-m", "pip", "--no-input", "--disable-pip-version-check"]
    subprocess.run([*pip, "wheel", "--no-deps", "--no-build-isolation", "-q", str(source), "-w", str(wheels)],
                   check=True, capture_output=True)
    (wheel,) = wheels.glob("*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    packages = [init.parent.relative_to(root).as_posix()  # every package in the tree, a new subpackage included
                for root, top in ((REPO, "pacact_sb3"), (REPO / "envs", "pacact_envs"))
                for init in (root / top).rglob("__init__.py")]
    assert {"pacact_sb3/evaluation", "pacact_sb3/reproduce", "pacact_envs/square_assembly"} <= set(packages)
    for package in packages:
        assert f"{package}/__init__.py" in names, package
    for yml in (REPO / "zoo_configs").glob("*.yml"):
        assert f"pacact_sb3/zoo_configs/{yml.name}" in names

    target, cwd = tmp_path / "site", tmp_path / "elsewhere"
    cwd.mkdir()
    subprocess.run([*pip, "install", "--no-deps", "-q", "--target", str(target), str(wheel)], check=True,
                   capture_output=True)
    script = f"""
import sys
import pacact_sb3, pacact_sb3.demo
from pacact_sb3.cli import main
assert pacact_sb3.__file__.startswith({str(target)!r}), pacact_sb3.__file__
assert str(pacact_sb3.demo.ZOO_CPU).startswith({str(target)!r}), pacact_sb3.demo.ZOO_CPU
assert main(["collect", "--env", "{ENV_ID}", "--episodes", "1", "--root", "ds", "--cameras"]) == 0
# the zoo file by its repository path, found in the package: train stops at the missing checkpoint
assert main(["train", "--env", "{ENV_ID}", "-conf", "zoo_configs/pac_ppo_cpu.yml", "--pretrained", "none"]) == 2
"""
    env = {**os.environ, "PYTHONPATH": str(target), "HF_HUB_OFFLINE": "1"}
    done = subprocess.run([sys.executable, "-c", script], cwd=cwd, env=env, capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    assert "pacact train: error: no checkpoint at none" in done.stderr
    assert (cwd / "ds" / "meta" / "info.json").is_file()


# ----------------------------------------------------------------------------- 7: pickled exceptions
@pytest.mark.parametrize("error", [ZooConfigError("a.yml", "MetalTouch-Contour-v0", "n_envs", "bad"),
                                   ZooConfigError("a.yml", None, None, "file not found"), UsageError("bad")])
def test_exceptions_survive_pickling(error):
    copy = pickle.loads(pickle.dumps(error))
    assert type(copy) is type(error) and str(copy) == str(error)


# ------------------------------------------------------------------------------------ 8: CLI errors
def test_cli_error_is_one_line_with_status_2_and_debug_shows_the_traceback(tmp_path, capsys, monkeypatch):
    argv = ["eval", "--env", ENV_ID, "--policy", str(tmp_path / "missing"), "--out", str(tmp_path / "e")]
    assert "no policy at" in cli_error(capsys, argv)
    with pytest.raises(FileNotFoundError, match="no policy at"):
        main(["--debug", *argv])
    monkeypatch.setenv("PACACT_DEBUG", "1")
    with pytest.raises(FileNotFoundError, match="no policy at"):
        main(argv)


def test_unexpected_error_exits_1_and_names_its_type(monkeypatch, capsys):
    import pacact_sb3.cli as cli

    def broken(args):
        raise RuntimeError("disk on fire")

    monkeypatch.setattr(cli, "_export", broken)
    err = cli_error(capsys, ["export", "--model", "m.zip", "--out", "o"], status=1)
    assert "RuntimeError: disk on fire" in err and "--debug" in err


def test_ctrl_c_exits_130_without_a_traceback(monkeypatch, capsys):
    import pacact_sb3.cli as cli

    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "_export", interrupted)
    assert main(["export", "--model", "m.zip", "--out", "o"]) == 130
    assert capsys.readouterr().err.strip() == "pacact export: interrupted"


# ---------------------------------------------------------------------------- 9: before the work
def test_eval_checks_out_episodes_and_every_policy_before_any_episode(tmp_path, state_ckpt, capsys, monkeypatch):
    import pacact_sb3.evaluation.rollout as rollout

    def no_episode(*args, **kwargs):
        raise AssertionError("an episode ran")

    monkeypatch.setattr(rollout, "_run_episode", no_episode)
    blocker = tmp_path / "a_file"
    blocker.write_text("notes")
    err = cli_error(capsys, ["eval", "--env", ENV_ID, "--policy", str(state_ckpt), "--out", str(blocker / "eval")])
    assert "cannot be created" in err and str(blocker) in err
    assert blocker.read_text() == "notes"
    out = tmp_path / "eval"
    err = cli_error(capsys, ["eval", "--env", ENV_ID, "--compare", str(state_ckpt), str(tmp_path / "gone.zip"),
                             "--out", str(out)])
    assert "gone.zip" in err and not out.exists()
    err = cli_error(capsys, ["eval", "--env", ENV_ID, "--policy", str(state_ckpt), "--episodes", "0", "--out",
                             str(out)])
    assert "--episodes must be >= 1" in err and not out.exists()
    err = cli_error(capsys, ["eval", "--env", ENV_ID, "--policy", str(state_ckpt), "--stochastic", "--out",
                             str(out)])
    assert "--stochastic" in err and ".zip" in err and not out.exists()
    err = cli_error(capsys, ["eval", "--env", ENV_ID, "--policy", str(state_ckpt), "--bf16", "--out", str(out)])
    assert "--bf16" in err and ".zip" in err and not out.exists()


@pytest.mark.parametrize(("key", "value", "problem"), [
    ("n_epochs", "two", "key 'n_epochs': expected a positive integer, got 'two'"),
    ("n_envs", "two", "key 'n_envs': expected a positive integer, got 'two'"),
    ("batch_size", 0, "key 'batch_size': expected a positive integer, got 0"),
    ("gamma", "high", "key 'gamma': expected a number"),
    ("ent_coef", [1], "key 'ent_coef': expected a number"),
    ("learning_rate", {"a": 1}, "key 'learning_rate': expected a number or a schedule"),
    ("seed", 3, "key 'seed': set the seed with `pacact train --seed`"),
])
def test_yaml_values_are_type_checked_naming_file_section_and_key(tiny_conf, key, value, problem):
    from pacact_sb3 import PACPPO

    path = tiny_conf(**{**TINY, key: value})
    with pytest.raises(ZooConfigError) as caught:
        build_run(path, ENV_ID, algo_cls=PACPPO)
    assert str(caught.value).startswith(f"{path} [{ENV_ID}] ") and problem in str(caught.value)


def test_params_values_are_checked_before_any_env_or_model(tmp_path, tiny_conf, state_ckpt, capsys):
    conf = tiny_conf(**TINY)
    logs = tmp_path / "logs"
    err = cli_error(capsys, ["train", "--env", ENV_ID, "-conf", str(conf), "--pretrained", str(state_ckpt), "-f",
                             str(logs), "-params", "n_epochs:two"])
    assert f"-params [{ENV_ID}] key 'n_epochs': expected a positive integer, got 'two'" in err
    assert not logs.exists()


# ------------------------------------------------------------------------------ 10: the right message
def test_unknown_env_id_lists_this_packages_ids(state_ckpt, tmp_path, capsys):
    err = cli_error(capsys, ["eval", "--env", "MetalTouch-Contur-v0", "--policy", str(state_ckpt), "--out",
                             str(tmp_path / "e")])
    assert "unknown env id 'MetalTouch-Contur-v0'" in err and "SquareAssembly-v0" in err and "Hopper" not in err


def test_export_of_a_missing_zip_names_that_file(tmp_path, capsys):
    err = cli_error(capsys, ["export", "--model", str(tmp_path / "x.zip"), "--out", str(tmp_path / "o")])
    assert f"no PAC-ACT model at {tmp_path / 'x.zip'}" in err and "x.zip.zip" not in err


def test_a_metal_touch_vision_policy_on_square_says_it_was_trained_for_another_env(tmp_path, capsys):
    contour = make_tiny_checkpoint(tmp_path / "contour", cameras=("front", "wrist"))
    err = cli_error(capsys, ["eval", "--env", "SquareAssembly-v0", "--policy", str(contour), "--episodes", "1",
                             "--out", str(tmp_path / "e")])
    assert "this policy was trained for another env" in err and "unknown camera" not in err
    assert "actions of size 6" in err and "SquareAssembly-v0 takes actions of size 7" in err


def test_edited_config_json_says_it_disagrees_with_the_weights(tmp_path):
    from pacact_sb3.lerobot_bridge import load_act_checkpoint

    edited = make_tiny_checkpoint(tmp_path / "act", **STATE_ONLY)
    config = json.loads((edited / "config.json").read_text())
    config["output_features"]["action"]["shape"] = [7]
    (edited / "config.json").write_text(json.dumps(config))
    with pytest.raises(ValueError, match="config.json and model.safetensors disagree"):
        load_act_checkpoint(edited)


@pytest.mark.parametrize("part", ["meta", "data", "meta/stats.json", "meta/episodes"])
def test_pretrain_on_an_incomplete_dataset_names_what_is_missing(dataset, tmp_path, capsys, part):
    broken = tmp_path / "dataset"
    shutil.copytree(dataset, broken)
    target = broken / part
    shutil.rmtree(target) if target.is_dir() else target.unlink()
    err = cli_error(capsys, ["pretrain", "--dataset", str(broken), "--preset", "tiny", "--out",
                             str(tmp_path / "act")])
    assert "is incomplete" in err and part.split("/")[0] in err and "offline" not in err.lower()
    assert not (tmp_path / "act").exists()


def test_a_wrong_length_chunk_names_the_expected_shape():
    env = ChunkStepWrapper(gym.make(ENV_ID, cameras=()), n_action_steps=4)
    env.reset(seed=0)
    try:
        with pytest.raises(ValueError, match=r"c·d_a = 4·6 = 24 values \(shape \(24,\)\), got shape \(23,\)"):
            env.step(np.zeros(23))
    finally:
        env.close()


# ------------------------------------------------------------------------------ 11: silent acceptance
def test_an_out_of_range_action_is_clipped_in_the_reward_too_and_flagged():
    from pacact_envs.metal_touch.scene import JOINT_RANGE

    env = gym.make(ENV_ID, cameras=())
    env.reset(seed=0)
    try:
        home = env.unwrapped.data.ctrl.copy()
        _, reward, *_, info = env.step(home)
        assert info["action_clipped"] is False
        _, reward, *_, info = env.step(np.full(6, 1e6))
        assert info["action_clipped"] is True
        low, high = JOINT_RANGE
        assert info["reward_terms"]["p_smooth"] >= -6 * (high - low) ** 2  # clipped targets, not 1e6 rad
        assert -1e3 < reward < 0.0
    finally:
        env.close()


@pytest.mark.parametrize("size", [2.7, 2.0, True, "4", 0])
def test_n_action_steps_must_be_a_positive_integer(size):
    env = gym.make(ENV_ID, cameras=())
    with pytest.raises(ValueError, match=r"n_action_steps \(c\) must be an integer >= 1"):
        ChunkStepWrapper(env, n_action_steps=size)
    env.close()


def test_pretrain_resume_refuses_fewer_steps_than_the_checkpoint_holds(dataset, tmp_path, capsys):
    from pacact_sb3.pretrain import pretrain, training_dir

    act = tmp_path / "act"
    pretrain(dataset, act, preset="tiny", steps=2, progress=False)
    shutil.rmtree(act)  # as if interrupted after its last training checkpoint
    train_dir = training_dir(act)
    before = snapshot(train_dir)
    err = cli_error(capsys, ["pretrain", "--dataset", str(dataset), "--preset", "tiny", "--out", str(act),
                             "--resume", "--steps", "1"])
    assert "already at 2 steps" in err
    assert not act.exists() and snapshot(train_dir) == before


# ------------------------------------------------------------------------------------- 12: clean exit
@pytest.mark.parametrize("env_id", [ENV_ID, "SquareAssembly-v0"])
def test_an_env_with_cameras_never_closed_exits_cleanly(env_id):
    script = f"import gymnasium as gym, pacact_envs\nenv = gym.make({env_id!r}, image_size=32)\nenv.reset(seed=0)\n"
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120,
                          env={**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), str(REPO / "envs")])})
    assert done.returncode == 0
    assert "EGLError" not in done.stderr and "Exception ignored" not in done.stderr, done.stderr[-2000:]
