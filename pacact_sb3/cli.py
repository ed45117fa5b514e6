"""The ``pacact`` command line: one subcommand per step of the pipeline.

An error is one line on stderr, ``pacact <command>: error: <problem>``, with exit status 2 for bad input
(as argparse's own) and 1 for anything else (130 after Ctrl-C); ``pacact --debug ...`` or ``PACACT_DEBUG=1``
shows the traceback.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from dataclasses import replace
from pathlib import Path

from .demo import STAGES, DemoConfig
from .metrics import PAPER_SEEDS, VALIDATION_SEED

QUICK_TIMESTEPS = 12_000  # pacact demo --quick: chunk steps per seed

# Errors in what the user gave (arguments, files, hyperparameters): exit status 2, like argparse's.
BAD_INPUT_ERRORS: tuple[type[BaseException], ...] = (ValueError, FileNotFoundError, FileExistsError,
                                                     NotADirectoryError, IsADirectoryError, PermissionError)


class UsageError(ValueError):
    """A bad command line, found after parsing (exit status 2)."""


def _check_env_id(env_id: str) -> None:
    from pacact_envs import check_env_id

    check_env_id(env_id)


def _writable_folder(path: str | Path, option: str) -> None:
    """Refuse an output folder that cannot be created or written, before any work (``option`` names the flag)."""
    path = Path(path).expanduser().absolute()
    if path.exists() and not path.is_dir():
        raise UsageError(f"{option} {path} is a file, not a folder")
    parent = path
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise UsageError(f"{option} {path} cannot be created: {parent} is a file")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise UsageError(f"{option} {path} cannot be written: no write permission in {parent}")


def _collect(args: argparse.Namespace) -> int:
    from pacact_envs.recording import record_dataset

    _check_env_id(args.env)
    summary = record_dataset(
        env_id=args.env,
        episodes=args.episodes,
        root=args.root,
        repo_id=args.repo_id,
        seed=args.seed,
        variability=args.variability,
        image_size=args.image_size,
        environment_state=args.environment_state,
        overwrite=args.overwrite,
        cameras=args.cameras,
        visual_meshes=args.visual_meshes,
        progress_state=args.progress_state,
        handle_state=args.handle_state,
    )
    print(summary)
    return 0


def _pretrain(args: argparse.Namespace) -> int:
    from .pretrain import pretrain

    if args.policy == "diffusion":
        from .diffusion import pretrain_diffusion

        out = pretrain_diffusion(args.dataset, args.out, preset=args.preset, steps=args.steps, seed=args.seed,
                                 device=args.device, resume=args.resume, overwrite=args.overwrite,
                                 repo_id=args.repo_id, log_dir=args.log_dir)
        print(f"checkpoint written to {out}")
        return 0
    out = pretrain(
        dataset_root=args.dataset,
        out_dir=args.out,
        preset=args.preset,
        repo_id=args.repo_id,
        steps=args.steps,
        resume=args.resume,
        seed=args.seed,
        device=args.device,
        log_dir=args.log_dir,
        overwrite=args.overwrite,
    )
    print(f"checkpoint written to {out}")
    return 0


def _eval(args: argparse.Namespace) -> int:
    from .evaluation.report import markdown_tables, write_report
    from .evaluation.rollout import evaluate
    from .evaluation.runners import load_runner

    paths = args.compare or [args.policy]
    if not paths or paths == [None]:
        raise UsageError("give --policy PATH or --compare PATH [PATH ...]")
    if args.episodes < 1:
        raise UsageError(f"--episodes must be >= 1, got {args.episodes}")
    if args.max_steps is not None and args.max_steps < 1:
        raise UsageError(f"--max-steps must be >= 1, got {args.max_steps}")
    if args.videos < 0:
        raise UsageError(f"--videos must be >= 0, got {args.videos}")
    _check_env_id(args.env)
    _writable_folder(args.out, "--out")
    missing = [path for path in paths if not Path(path).exists()]
    if missing:
        raise FileNotFoundError(f"no policy at {', '.join(missing)}")
    zips = {path for path in paths if Path(path).suffix == ".zip"}
    if args.stochastic and not zips:
        raise UsageError("--stochastic samples a PAC-ACT .zip's chunks at its learnt σ: give one")
    if args.bf16 and not zips:
        raise UsageError("--bf16 runs a PAC-ACT .zip's deployed actor in bfloat16: give one")
    if args.bf16 and args.stochastic:
        raise UsageError("--bf16 runs the deterministic mean; drop --stochastic")
    # every policy loads before any episode; --stochastic and --bf16 apply to the zips (the others have no σ)
    runners = [load_runner(path, device=args.device, stochastic=args.stochastic and path in zips,
                           bf16=args.bf16 and path in zips)
               for path in paths]
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryFile(dir=out):  # writable (also where permissions are not the whole story)
        pass
    results = [
        evaluate(runner, args.env, seeds=args.seeds, episodes=args.episodes, max_steps=args.max_steps,
                 video_dir=args.out, video_episodes=args.videos)
        for runner in runners
    ]
    report = write_report(results, args.out)
    print(markdown_tables(results))
    print(f"report: {report}")
    return 0


def _train(args: argparse.Namespace) -> int:
    from .train import train
    from .zoo import parse_overrides

    _check_env_id(args.env)
    final = train(
        env_id=args.env, conf=args.conf, pretrained=args.pretrained, log_folder=args.log_folder, algo=args.algo,
        seed=args.seed, params=parse_overrides(args.params), n_timesteps=args.n_timesteps,
        save_freq=args.save_freq, eval_freq=args.eval_freq, eval_episodes=args.eval_episodes, device=args.device,
        progress_bar=not args.no_progress,
    )
    print(f"final model: {final}")
    return 0


def _export(args: argparse.Namespace) -> int:
    if args.format == "onnx":
        from .deploy import export_onnx

        out = export_onnx(args.model, args.out, overwrite=args.overwrite)
        print(f"ONNX actor written to {out} (+ {out.with_suffix('.json').name}); evaluate it with "
              f"pacact eval --policy {out}")
        return 0
    if Path(args.model).is_dir():  # a LeRobot checkpoint: the same policy, run with another execution
        from .lerobot_bridge import reconfigure_execution

        if args.n_action_steps is None:
            raise ValueError("exporting a LeRobot checkpoint changes how it executes: pass --n-action-steps")
        out = reconfigure_execution(args.model, args.out, args.n_action_steps, args.temporal_ensemble_coeff,
                                    overwrite=args.overwrite)
        print(f"LeRobot ACT checkpoint written to {out}: {args.model}'s weights, executing {args.n_action_steps} "
              "action(s) per chunk" + (" with temporal ensembling" if args.temporal_ensemble_coeff else ""))
        return 0
    from .pac_ppo import PACPPO

    if not Path(args.model).is_file():  # SB3 would look for <model>.zip
        raise FileNotFoundError(f"no PAC-ACT model at {args.model}")
    if args.temporal_ensemble_coeff is not None:
        raise ValueError("--temporal-ensemble-coeff re-configures a LeRobot checkpoint: export the .zip first, "
                         "then pass the exported folder as --model")
    model = PACPPO.load(args.model, device="cpu")
    out = model.export_lerobot(args.out, overwrite=args.overwrite, n_action_steps=args.n_action_steps)
    print(f"LeRobot ACT checkpoint written to {out} (load it with ACTPolicy.from_pretrained)")
    return 0


def demo_config(args: argparse.Namespace) -> DemoConfig:
    """The :class:`DemoConfig` of ``pacact demo``'s arguments (``--quick``: :data:`QUICK_TIMESTEPS`)."""
    timesteps, validation_freq = args.timesteps, args.validation_freq
    if args.quick:  # half the cpu preset's Contour budget, validated half as often
        if timesteps is not None:
            raise ValueError("--quick sets the PAC-ACT chunk steps itself: give --quick or --timesteps, not both")
        timesteps, validation_freq = QUICK_TIMESTEPS, 2 * validation_freq
    return DemoConfig(env_id=args.env, demonstrations=args.demonstrations, pretrain_preset=args.pretrain_preset,
                      pretrain_steps=args.pretrain_steps,
                      pacact_timesteps=timesteps, eval_episodes=args.episodes,
                      eval_seeds=tuple(args.seeds), pacact_seeds=tuple(args.train_seeds),
                      validation_freq=validation_freq, validation_episodes=args.validation_episodes)


def _demo(args: argparse.Namespace) -> int:
    from .demo import run_demo

    run_demo(args.out, demo_config(args), results_dir=args.results, until=args.until)
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    from .reproduce import get_budget, reproduce

    budget = get_budget(args.budget)
    if args.scaling_seeds:
        budget = replace(budget, scaling_seeds=tuple(args.scaling_seeds))
    for report in reproduce(args.experiment, budget, args.out, envs=tuple(args.env) if args.env else None,
                            results_dir=args.results):
        print(f"report: {report}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="pacact", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--debug", action="store_true",
                        help="show the traceback of an error (also: environment variable PACACT_DEBUG=1)")
    sub = parser.add_subparsers(dest="command", required=True)

    collect = sub.add_parser(
        "collect",
        help="record scripted-expert demonstrations as a LeRobotDataset (v3)",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=(
            "examples:\n"
            "  pacact collect --env MetalTouch-Contour-v0 --episodes 50 --root runs/contour/dataset\n"
            "  pacact collect --env SquareAssembly-v0 --episodes 50 --root runs/square/dataset \\\n"
            "      --cameras --environment-state      # state-only (the square_cpu preset's inputs)"
        ),
    )
    collect.add_argument("--env", required=True, help="gymnasium id, e.g. MetalTouch-Contour-v0")
    collect.add_argument("--episodes", type=int, required=True, help="successful episodes to keep")
    collect.add_argument("--root", required=True, help="dataset folder to create")
    collect.add_argument("--repo-id", default=None, help="LeRobot repo_id (default: local/<env id>)")
    collect.add_argument("--seed", type=int, default=0, help="first reset seed; episode i uses seed + i")
    collect.add_argument("--variability", type=float, default=1.0, help="expert variability (0 = nominal)")
    collect.add_argument("--image-size", type=int, default=96, help="camera resolution (paper: 512)")
    collect.add_argument("--environment-state", action="store_true",
                         help="also record observation.environment_state (Metal Touch: the part's position; "
                              "Square Assembly: the nut's pose)")
    collect.add_argument("--progress-state", action="store_true",
                         help="Metal Touch, with --environment-state: append the regions' touched flags (for "
                              "state-only policies on Diamond and Cross, whose states repeat)")
    collect.add_argument("--handle-state", action="store_true",
                         help="Square Assembly, with --environment-state: append the nut handle's position "
                              "relative to the end effector (what the grasp steers by)")
    collect.add_argument("--visual-meshes", action="store_true",
                         help="render the arm with robosuite's detailed meshes (what zoo_configs/pac_ppo.yml "
                              "post-trains with); recorded with the dataset and checked at `pacact train`")
    collect.add_argument("--cameras", nargs="*", default=None, metavar="NAME",
                         help="cameras to record (default: all of the env's; Metal Touch front wrist, Square "
                              "Assembly agentview eye_in_hand); the flag with no name records none (state-only)")
    collect.add_argument("--overwrite", action="store_true", help="replace an existing dataset at --root")
    collect.set_defaults(func=_collect)

    pre = sub.add_parser(
        "pretrain",
        help="behaviour-clone LeRobot's ACTPolicy on a collected dataset",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="example:\n  pacact pretrain --dataset runs/contour/dataset --preset cpu --out runs/contour/act",
    )
    pre.add_argument("--dataset", required=True, help="LeRobotDataset folder written by `pacact collect`")
    pre.add_argument("--out", required=True, help="checkpoint folder to write (LeRobot format)")
    pre.add_argument("--policy", choices=("act", "diffusion"), default="act",
                     help="LeRobot policy type (diffusion: LeRobot's DiffusionPolicy, needs lerobot[diffusion])")
    pre.add_argument("--preset", default="cpu",
                     help="act: paper | cpu | cpu_k20 | square_cpu | square_cpu_24k | tiny; "
                          "diffusion: paper | cpu | tiny")
    pre.add_argument("--repo-id", default=None, help="the dataset's repo_id (default: read from the folder)")
    pre.add_argument("--steps", type=int, default=None, help="override the preset's training steps")
    pre.add_argument("--resume", action="store_true", help="continue an interrupted run from its last checkpoint")
    pre.add_argument("--seed", type=int, default=0)
    pre.add_argument("--device", default="cpu")
    pre.add_argument("--log-dir", default=None, help="tensorboard folder (default: <out>.training/logs)")
    pre.add_argument("--overwrite", action="store_true", help="replace an existing --out checkpoint")
    pre.set_defaults(func=_pretrain)

    ev = sub.add_parser(
        "eval",
        help="evaluate policies with the paper's metrics (success, completion, force safety, latency)",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=(
            "examples:\n"
            "  pacact eval --env MetalTouch-Contour-v0 --policy runs/contour/act --episodes 50 --seeds 22 32 42\n"
            "  pacact eval --env MetalTouch-Contour-v0 --compare runs/contour/act runs/contour/pacact.zip"
        ),
    )
    ev.add_argument("--env", required=True, help="gymnasium id")
    ev.add_argument("--policy", default=None,
                    help="LeRobot ACT checkpoint folder (or lerobot-train output), PAC-ACT .zip, or exported .onnx")
    ev.add_argument("--compare", nargs="+", default=None, help="several policies, side by side")
    ev.add_argument("--episodes", type=int, default=50, help="episodes per seed")
    ev.add_argument("--seeds", type=int, nargs="+", default=list(PAPER_SEEDS))
    ev.add_argument("--max-steps", type=int, default=None,
                    help="evaluation limit (default: Metal Touch 600 as the paper, else the env's horizon: Square 500)")
    ev.add_argument("--videos", type=int, default=0, help="write MP4s of the first N episodes")
    ev.add_argument("--out", default="runs/eval", help="folder for results.json, report.md, plots")
    ev.add_argument("--device", default="cpu")
    ev.add_argument("--stochastic", action="store_true",
                    help="sample PAC-ACT chunks from π_θ at the learnt σ (not the paper's protocol, which runs the "
                         "mean); reported as '<name> (sampled)'")
    ev.add_argument("--bf16", action="store_true",
                    help="run PAC-ACT zips' deployed actor in CPU bfloat16 autocast (faster where the CPU has BF16 "
                         "units; not exact, README 'Deployed actor'); reported as '<name> (bf16)'")
    ev.set_defaults(func=_eval)

    tr = sub.add_parser(
        "train",
        help="post-train a pretrained ACT with PAC-ACT from a zoo-style YAML file",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=(
            "examples:\n"
            "  pacact train --algo pac_ppo --env MetalTouch-Contour-v0 -conf zoo_configs/pac_ppo_cpu.yml \\\n"
            "      --pretrained runs/contour/act -f logs/\n"
            "  pacact train ... -params n_epochs:2 learning_rate:lin_3e-5   # override YAML keys\n"
            "Running the same command again resumes from the newest checkpoint in the run folder."
        ),
    )
    tr.add_argument("--algo", default="pac_ppo", help="algorithm (pac_ppo)")
    tr.add_argument("--env", required=True, help="gymnasium id; the YAML section of that name is used")
    tr.add_argument("-conf", "--conf", required=True, help="zoo-style hyperparameter YAML")
    tr.add_argument("--pretrained", default=None, help="LeRobot ACT checkpoint folder (policy + frozen baseline)")
    tr.add_argument("-f", "--log-folder", default="logs", help="runs go to <folder>/<algo>/<env>_s<seed>/")
    tr.add_argument("--seed", type=int, default=0)
    tr.add_argument("-params", "--params", nargs="+", default=None, metavar="KEY:VALUE",
                    help="override hyperparameters, e.g. n_epochs:4 policy_kwargs:\"dict(log_std_init=-5)\"")
    tr.add_argument("-n", "--n-timesteps", type=int, default=None, help="override n_timesteps (chunk steps)")
    tr.add_argument("--save-freq", type=int, default=1000, help="chunk steps between checkpoints (0: off)")
    tr.add_argument("--eval-freq", type=int, default=2000, help="chunk steps between evaluations (0: off)")
    tr.add_argument("--eval-episodes", type=int, default=10)
    tr.add_argument("--device", default="cpu")
    tr.add_argument("--no-progress", action="store_true", help="no progress bar")
    tr.set_defaults(func=_train)

    ex = sub.add_parser(
        "export",
        help="write a PAC-ACT model's actor back as a LeRobot ACT checkpoint, or as an ONNX file",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=(
            "examples:\n"
            "  pacact export --model logs/pac_ppo/MetalTouch-Contour-v0_s0/final_model.zip --out runs/act_ft\n"
            "  pacact export --model logs/pac_ppo/SquareAssembly-v0_s22/final_model.zip --out runs/act_c2 "
            "--n-action-steps 2\n"
            "  pacact export --model runs/act --out runs/act_c2 --n-action-steps 2   # a LeRobot checkpoint, "
            "replanning every 2 steps\n"
            "  pacact export --model runs/act --out runs/act_te --n-action-steps 1 --temporal-ensemble-coeff 0.01\n"
            "  pacact export --format onnx --model logs/.../final_model.zip --out runs/actor.onnx"
        ),
    )
    ex.add_argument("--model", required=True,
                    help="PAC-ACT .zip, or a LeRobot ACT checkpoint folder (lerobot: re-configured to "
                         "--n-action-steps; onnx: exported)")
    ex.add_argument("--out", required=True, help="checkpoint folder to write (lerobot), or an .onnx file (onnx)")
    ex.add_argument("--format", choices=("lerobot", "onnx"), default="lerobot",
                    help="lerobot: a LeRobot ACT checkpoint; onnx: the deployed actor for ONNX Runtime "
                         "(raw observation in, env-unit chunk out) + a JSON of its inputs, output and c")
    ex.add_argument("--n-action-steps", type=int,
                    help="lerobot: actions executed per chunk before replanning (default for a .zip: the c it "
                         "was trained at; required for a LeRobot checkpoint)")
    ex.add_argument("--temporal-ensemble-coeff", type=float,
                    help="lerobot, from a LeRobot checkpoint: LeRobot's ACT temporal ensembling with this weight "
                         "(its default 0.01; needs --n-action-steps 1)")
    ex.add_argument("--overwrite", action="store_true")
    ex.set_defaults(func=_export)

    defaults = DemoConfig()
    demo = sub.add_parser(
        "demo",
        help="the whole pipeline on one Metal Touch task at CPU scale: BC vs PAC-ACT's final models, report",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=(
            "examples:\n  pacact demo --out runs/demo      # Contour, 2.4e4 chunks a seed, ~35 min, resumable\n"
            "  pacact demo --quick --out runs/quick   # 1.2e4 chunks, validated every 2,000 (14 min)\n"
            "  pacact demo --env MetalTouch-Diamond-v0 --pretrain-preset cpu_k20 --out runs/diamond --results results\n"
            "Stages: collect -> pretrain -> evaluate BC -> PAC-ACT (3 seeds, one per core at once, validated) ->\n"
            "export the final models -> evaluate them (and each seed's best validated checkpoint, labelled) -> report."
        ),
    )
    demo.add_argument("--env", default=defaults.env_id,
                      help="MetalTouch-{Contour,Diamond,Cross}-v0; SquareAssembly-v0 with --pretrain-preset "
                           "square_cpu_24k")
    demo.add_argument("--out", default="runs/demo", help="run folder")
    demo.add_argument("--results", default=None, metavar="DIR",
                      help="also copy the report, summary.json and plots to DIR/<env id>/ (e.g. results)")
    demo.add_argument("--demonstrations", type=int, default=defaults.demonstrations)
    demo.add_argument("--pretrain-preset", default=defaults.pretrain_preset,
                      help="BC preset (cpu; Diamond and Cross: cpu_k20, with the zoo file's progress flags)")
    demo.add_argument("--pretrain-steps", type=int, default=defaults.pretrain_steps, help="default: the preset's")
    demo.add_argument("--timesteps", type=int, default=defaults.pacact_timesteps,
                      help="PAC-ACT chunk steps per seed (default: zoo_configs/pac_ppo_cpu.yml's n_timesteps)")
    demo.add_argument("--quick", action="store_true",
                      help=f"{QUICK_TIMESTEPS} chunk steps per seed and half as many validations (Contour: "
                           "88.9%% +- 6.0%% there against 97.6%% +- 1.4%% at the preset's 2.4e4, README)")
    demo.add_argument("--episodes", type=int, default=defaults.eval_episodes, help="evaluation episodes per seed")
    demo.add_argument("--seeds", type=int, nargs="+", default=list(defaults.eval_seeds), help="test evaluation seeds")
    demo.add_argument("--train-seeds", type=int, nargs="+", default=list(defaults.pacact_seeds),
                      help="PAC-ACT training seeds, trained at once (one process each)")
    demo.add_argument("--validation-freq", type=int, default=defaults.validation_freq,
                      help="chunk steps between validation evaluations (learning curve, best_model.zip)")
    demo.add_argument("--validation-episodes", type=int, default=defaults.validation_episodes,
                      help=f"deterministic episodes per validation evaluation (seed {VALIDATION_SEED})")
    demo.add_argument("--until", choices=list(STAGES), default=None, metavar="STAGE",
                      help=f"stop after this stage ({', '.join(STAGES)}), e.g. pretrain: the dataset and BC an "
                           "experiment starts from; rerun without it to go on")
    demo.set_defaults(func=_demo)

    rep = sub.add_parser(
        "reproduce",
        help="the paper's experiments at a tiny, cpu or paper budget, resumable, results with provenance",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog=(
            "examples:\n  pacact reproduce latency --budget cpu --out runs/reproduce --results results/reproduce\n"
            "  pacact reproduce data_scaling --budget cpu --env MetalTouch-Contour-v0 --out runs/reproduce\n"
            "  pacact reproduce all --budget paper --out runs/paper      # GPU\n"
            "Rerun the same command to resume: finished stages are skipped. Measured cpu figures: results/README.md."
        ),
    )
    rep.add_argument("experiment", choices=("success", "latency", "data_scaling", "before_after", "ablations",
                                            "sparse_reward", "all"))
    rep.add_argument("--budget", default="cpu", choices=("tiny", "cpu", "paper"),
                     help="tiny: seconds (tests); cpu: 2 cores; paper: the paper's scale (GPU)")
    rep.add_argument("--out", default="runs/reproduce", help="run folder (datasets, checkpoints, runs, reports)")
    rep.add_argument("--results", default=None, metavar="DIR", help="also copy each report to DIR/<experiment>/")
    rep.add_argument("--env", nargs="+", default=None,
                     help="only these tasks (success, before_after, data_scaling)")
    rep.add_argument("--scaling-seeds", type=int, nargs="+", default=None, metavar="SEED",
                     help="data_scaling: these pretraining seeds instead of the budget's (cpu: 0 1)")
    rep.set_defaults(func=_reproduce)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run one ``pacact`` command; return its exit status (errors: one line on stderr, see the module doc).

    :param argv: the arguments (default: ``sys.argv[1:]``).
    """
    args = build_parser().parse_args(argv)
    if args.debug or os.environ.get("PACACT_DEBUG", "") not in ("", "0"):
        return args.func(args)  # errors propagate with their traceback
    try:
        return args.func(args)
    except KeyboardInterrupt:  # what was saved has been said (e.g. train's checkpoint); no traceback
        print(f"pacact {args.command}: interrupted", file=sys.stderr)
        return 130
    except BAD_INPUT_ERRORS as err:
        print(f"pacact {args.command}: error: {_message(err)}", file=sys.stderr)
        return 2
    except Exception as err:
        print(f"pacact {args.command}: error: {type(err).__name__}: {_message(err)} (run `pacact --debug "
              f"{args.command} ...` for the traceback)", file=sys.stderr)
        return 1


def _message(err: BaseException) -> str:
    """The exception's text (a KeyError's is its key, quoted), or its type when it has none."""
    text = str(err.args[0]) if isinstance(err, KeyError) and err.args else str(err)
    return text or type(err).__name__


if __name__ == "__main__":
    sys.exit(main())
