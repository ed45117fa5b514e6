"""What is saved stays usable and is never lost by mistake: standalone zips, atomic saves, resume, reruns,
``--overwrite`` that replaces only checkpoints."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import gymnasium as gym
import numpy as np
import pacact_envs  # noqa: F401  (registers the env ids)
import pytest
import stable_baselines3.common.base_class as sb3_base
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.env_util import make_vec_env
from tiny_act import STATE_ONLY, make_tiny_checkpoint

from pacact_sb3 import PACPPO, ChunkStepWrapper
from pacact_sb3.cli import main
from pacact_sb3.pretrain import pretrain
from pacact_sb3.train import latest_checkpoint, train

torch.set_num_threads(1)
ENV_ID = "MetalTouch-Contour-v0"


def _venv():
    return make_vec_env(ENV_ID, n_envs=2, seed=0, env_kwargs=STATE_ONLY, wrapper_class=ChunkStepWrapper,
                        wrapper_kwargs=dict(n_action_steps=4))


def _obs():
    env = gym.make(ENV_ID, **STATE_ONLY)
    obs, _ = env.reset(seed=7)
    env.close()
    return obs


@pytest.fixture()
def conf(tiny_conf):
    return tiny_conf(learning_rate=1e-4)


@pytest.fixture()
def trained_zip(tmp_path, monkeypatch):
    """A model post-trained from a checkpoint given by a *relative* path, saved; and its prediction."""
    monkeypatch.chdir(tmp_path)
    make_tiny_checkpoint(tmp_path / "act", **STATE_ONLY)
    model = PACPPO("ACTPolicy", _venv(), n_steps=4, batch_size=8, n_epochs=1, learning_rate=1e-4, seed=0,
                   policy_kwargs=dict(pretrained_path="act"))
    model.learn(8)
    with torch.no_grad():
        model.policy.actor.act.action_head.bias.add_(0.01)  # the saved actor clearly differs from the checkpoint
    model.save(tmp_path / "model.zip")
    return tmp_path / "model.zip", model.predict(_obs(), deterministic=True)[0]


def test_zip_loads_from_elsewhere_with_the_checkpoint_moved_replaced_or_gone(trained_zip, tmp_path, monkeypatch):
    path, expected = trained_zip
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)  # the relative "act" no longer resolves from here

    def predictions():
        return [cls.load(path, device="cpu").predict(_obs(), deterministic=True)[0] for cls in (PACPPO, PPO)]

    for prediction in predictions():
        np.testing.assert_allclose(prediction, expected, atol=1e-6)
    shutil.move(tmp_path / "act", tmp_path / "moved")
    for prediction in predictions():
        np.testing.assert_allclose(prediction, expected, atol=1e-6)
    make_tiny_checkpoint(tmp_path / "act", seed=1, **STATE_ONLY)  # another checkpoint
    for prediction in predictions():
        np.testing.assert_allclose(prediction, expected, atol=1e-6)  # its statistics do not leak in

    # Training on needs the pretrained weights (the frozen baseline): the replacement is refused by its digest,
    # a missing folder is named, and the moved one is accepted where it now is.
    with pytest.raises(ValueError, match="not the checkpoint this model was post-trained from"):
        PACPPO.load(path, env=_venv()).learn(8)
    shutil.rmtree(tmp_path / "act")
    with pytest.raises(FileNotFoundError, match="baseline_path"):
        PACPPO.load(path, env=_venv()).learn(8)
    model = PACPPO.load(path, env=_venv(), baseline_path=tmp_path / "moved")
    model.learn(8, reset_num_timesteps=False)
    assert model.num_timesteps == 16


def test_export_of_a_standalone_zip_keeps_the_rendering_and_processors(trained_zip, tmp_path):
    path, expected = trained_zip
    shutil.rmtree(tmp_path / "act")
    assert main(["export", "--model", str(path), "--out", str(tmp_path / "exported")]) == 0
    from pacact_sb3.lerobot_bridge import load_act_checkpoint, observation_to_batch

    policy, pre, post = load_act_checkpoint(tmp_path / "exported")
    with torch.no_grad():
        chunk = post(policy.predict_action_chunk(pre(observation_to_batch(_obs()))))[0, :4].reshape(-1).numpy()
    np.testing.assert_allclose(chunk, expected, atol=1e-5)
    assert policy.config.n_action_steps == 4  # the c it was trained at, unless --n-action-steps says otherwise
    assert main(["export", "--model", str(path), "--out", str(tmp_path / "c2"), "--n-action-steps", "2"]) == 0
    assert load_act_checkpoint(tmp_path / "c2")[0].config.n_action_steps == 2


def test_export_of_a_lerobot_checkpoint_changes_only_its_execution(state_ckpt, tmp_path, capsys):
    """pacact export --model FOLDER: the same weights and processors, executing N actions per chunk or with
    temporal ensembling; a bad N or ensembling with N > 1 is refused before anything is written."""
    from pacact_sb3.lerobot_bridge import checkpoint_digest, load_act_checkpoint, observation_to_batch

    assert main(["export", "--model", str(state_ckpt), "--out", str(tmp_path / "c2"), "--n-action-steps", "2"]) == 0
    assert checkpoint_digest(tmp_path / "c2") == checkpoint_digest(state_ckpt)
    copy, source = load_act_checkpoint(tmp_path / "c2"), load_act_checkpoint(state_ckpt)
    assert copy[0].config.n_action_steps == 2 != source[0].config.n_action_steps
    with torch.no_grad():
        chunks = [post(policy.predict_action_chunk(pre(observation_to_batch(_obs()))))
                  for policy, pre, post in (copy, source)]
    torch.testing.assert_close(chunks[0], chunks[1])
    te = tmp_path / "te"
    assert main(["export", "--model", str(state_ckpt), "--out", str(te), "--n-action-steps", "1",
                 "--temporal-ensemble-coeff", "0.01"]) == 0
    assert load_act_checkpoint(te)[0].config.temporal_ensemble_coeff == 0.01
    capsys.readouterr()
    for bad, message in ((["--n-action-steps", "0"], "n_action_steps must be in [1, "),
                         (["--n-action-steps", "2", "--temporal-ensemble-coeff", "0.01"], "needs n_action_steps 1"),
                         ([], "pass --n-action-steps")):
        assert main(["export", "--model", str(state_ckpt), "--out", str(tmp_path / "bad"), *bad]) == 2
        assert message in capsys.readouterr().err
    assert not (tmp_path / "bad").exists()


def test_a_kill_during_save_leaves_the_previous_zip(trained_zip, monkeypatch):
    path, _ = trained_zip
    before = path.read_bytes()
    model = PACPPO.load(path, device="cpu")
    original = sb3_base.save_to_zip_file

    def killed(save_path, *args, **kwargs):
        save_path.write(b"PK\x03\x04 half a zip")
        raise KeyboardInterrupt

    monkeypatch.setattr(sb3_base, "save_to_zip_file", killed)
    with pytest.raises(KeyboardInterrupt):
        model.save(path)
    monkeypatch.setattr(sb3_base, "save_to_zip_file", original)
    assert path.read_bytes() == before
    assert sorted(p.name for p in path.parent.iterdir() if p.name.startswith(".")) == []  # no temporary left


def _run(conf, ckpt, log, **kwargs):
    return train(ENV_ID, conf, pretrained=ckpt, log_folder=log, eval_freq=0, progress_bar=False, verbose=0,
                 **kwargs)


def test_truncated_newest_checkpoint_falls_back(conf, tmp_path):
    ckpt = make_tiny_checkpoint(tmp_path / "act", **STATE_ONLY)
    final = _run(conf, ckpt, tmp_path / "logs", save_freq=8)
    run_dir = final.parent
    newest = latest_checkpoint(run_dir)
    assert newest.name == "rl_model_16_steps.zip"
    newest.write_bytes(newest.read_bytes()[:1000])  # a kill during a save by another writer
    final.unlink()
    with pytest.warns(UserWarning, match="unreadable"):
        assert latest_checkpoint(run_dir).name == "rl_model_8_steps.zip"
    with pytest.warns(UserWarning, match="unreadable"):
        resumed = PACPPO.load(_run(conf, ckpt, tmp_path / "logs", save_freq=8))
    assert resumed.num_timesteps == 16


def test_finished_run_is_left_alone_and_changed_hyperparameters_are_refused(conf, tmp_path, capsys):
    ckpt = make_tiny_checkpoint(tmp_path / "act", **STATE_ONLY)
    final = _run(conf, ckpt, tmp_path / "logs", save_freq=0)
    run_dir = final.parent
    saved = {p: p.read_bytes() for p in (final, run_dir / "config.yml")}
    assert _run(conf, ckpt, tmp_path / "logs", save_freq=0) == final
    assert "is finished (16 chunk steps): nothing to do" in capsys.readouterr().out
    assert {p: p.read_bytes() for p in saved} == saved
    with pytest.raises(ValueError, match=r"n_epochs: 1 -> 2"):
        _run(conf, ckpt, tmp_path / "logs", save_freq=0, params={"n_epochs": 2})
    assert {p: p.read_bytes() for p in saved} == saved
    longer = PACPPO.load(_run(conf, ckpt, tmp_path / "logs", save_freq=0, n_timesteps=24))
    assert longer.num_timesteps == 24 and longer._n_updates == 3  # continued from the final model


def test_resume_compares_policy_kwargs_by_value_not_by_spelling(tiny_conf, tmp_path):
    """The zoo writes policy_kwargs as a string, ``-params`` gives a dict: the same values resume."""
    conf = tiny_conf(learning_rate=1e-4, policy_kwargs="dict(log_std_init=-3.0)")
    ckpt = make_tiny_checkpoint(tmp_path / "act", **STATE_ONLY)
    _run(conf, ckpt, tmp_path / "logs", save_freq=0)
    longer = _run(conf, ckpt, tmp_path / "logs", save_freq=0, n_timesteps=24,
                  params={"policy_kwargs": {"log_std_init": -3.0}})
    assert PACPPO.load(longer).num_timesteps == 24
    with pytest.raises(ValueError, match="policy_kwargs"):
        _run(conf, ckpt, tmp_path / "logs", save_freq=0, n_timesteps=32,
             params={"policy_kwargs": {"log_std_init": -2.0}})


@pytest.mark.parametrize("steps", [0, -5])
def test_non_positive_step_counts_are_refused(conf, tmp_path, steps):
    with pytest.raises(ValueError, match="positive"):
        _run(conf, tmp_path, tmp_path / "logs", save_freq=0, n_timesteps=steps)
    assert not (tmp_path / "logs").exists()


def test_overwrite_replaces_only_a_checkpoint(trained_zip, tmp_path, capsys):
    path, _ = trained_zip
    dataset = tmp_path / "dataset"
    main(["collect", "--env", ENV_ID, "--episodes", "1", "--root", str(dataset), "--cameras",
          "--environment-state"])
    notes = tmp_path / "notes"
    notes.mkdir()
    (notes / "todo.txt").write_text("keep me")
    plain = tmp_path / "plain.txt"
    plain.write_text("keep me too")
    for target, what in ((plain, "is a file"), (notes, "not a LeRobot checkpoint"), (dataset, "LeRobot dataset")):
        before = sorted((p.relative_to(tmp_path), p.read_bytes() if p.is_file() else b"")
                        for p in [target, *target.rglob("*")] if p.is_file())
        with pytest.raises(FileExistsError, match=what):
            pretrain(dataset, target, preset="tiny", overwrite=True, progress=False)
        assert main(["export", "--model", str(path), "--out", str(target), "--overwrite"]) == 2
        assert what in capsys.readouterr().err
        after = sorted((p.relative_to(tmp_path), p.read_bytes() if p.is_file() else b"")
                       for p in [target, *target.rglob("*")] if p.is_file())
        assert after == before
    exported = tmp_path / "exported"
    main(["export", "--model", str(path), "--out", str(exported)])
    main(["export", "--model", str(path), "--out", str(exported), "--overwrite"])  # a checkpoint: replaced
    assert (exported / "model.safetensors").is_file()



# --------------------------------------------------------------------------------- killed mid-work (SIGKILL)
def _killed_when(command: list[str], ready, cwd: Path, timeout: float = 240.0) -> None:
    """Start ``command`` (a Python process), SIGKILL it once ``ready()`` holds (it must still be running)."""
    process = subprocess.Popen([sys.executable, "-c", *command], cwd=cwd, stdout=subprocess.DEVNULL,
                               stderr=subprocess.PIPE, env={**os.environ, "OMP_NUM_THREADS": "1"})
    deadline = time.monotonic() + timeout
    while not ready():
        assert process.poll() is None, f"finished before it could be killed: {process.stderr.read()[-2000:]}"
        assert time.monotonic() < deadline, "never got ready"
        time.sleep(0.05)
    process.send_signal(signal.SIGKILL)
    process.wait()


def test_collection_killed_leaves_no_dataset_that_looks_complete(tmp_path):
    """A killed collection leaves no dataset, and the next collection of that root removes its staging folder."""
    root = tmp_path / "dataset"
    code = ("from pacact_sb3.cli import main; "
            f"main(['collect', '--env', '{ENV_ID}', '--episodes', '200', '--root', '{root}', '--cameras'])")
    def writing():  # LeRobot has started writing episodes into the staging folder
        return any((p / "dataset" / "meta").exists() for p in tmp_path.glob("dataset.partial-*"))

    _killed_when([code], writing, tmp_path)
    assert not root.exists()
    (live := tmp_path / "dataset.partial-live").mkdir()  # another recording of the same root, still running
    (live / "owner.pid").write_text(str(os.getpid()))
    main(["collect", "--env", ENV_ID, "--episodes", "1", "--root", str(root), "--cameras"])
    assert (root / "meta" / "info.json").is_file()
    # The killed run's staging folder is gone, the live one's is not.
    assert [p.name for p in tmp_path.glob("dataset.partial-*")] == ["dataset.partial-live"]


def test_pretrain_and_train_killed_resume(conf, tmp_path):
    dataset = tmp_path / "dataset"
    main(["collect", "--env", ENV_ID, "--episodes", "1", "--root", str(dataset), "--cameras", "--environment-state"])
    out = tmp_path / "act"
    code = ("from dataclasses import replace; from pacact_sb3.pretrain import PRESETS, pretrain; "
            f"pretrain('{dataset}', '{out}', preset=replace(PRESETS['tiny'], steps=2000, save_freq=2), progress=False)")
    last = tmp_path / "act.training" / "checkpoints" / "last"
    _killed_when([code], lambda: last.exists(), tmp_path)
    assert not out.exists()
    pretrain(dataset, out, preset="tiny", steps=6, resume=True, progress=False)
    assert json.loads((out / "pretrain_info.json").read_text())["steps"] == 6

    log = tmp_path / "logs"
    code = ("from pacact_sb3.train import train; "
            f"train('{ENV_ID}', '{conf}', pretrained='{out}', log_folder='{log}', n_timesteps=100000, save_freq=8, "
            "eval_freq=0, progress_bar=False, verbose=0)")
    checkpoints = log / "pac_ppo" / f"{ENV_ID}_s0" / "checkpoints"
    _killed_when([code], lambda: checkpoints.exists() and any(checkpoints.glob("rl_model_*.zip")), tmp_path)
    resumed = PACPPO.load(_run(conf, out, log, save_freq=8, n_timesteps=24))
    assert resumed.num_timesteps == 24
