"""Session 55: how well the critic explains the returns when the actor's updates use it, read from the runs'
tensorboard logs. Per run: the explained variance of the updates in which the actor moved (``train/critic_warmup``
0), over its first 3 such updates and its six sixths, beside the rollouts' success under the training noise, and
over the warm-up's first and last 3 updates (the actor frozen)::

    .venv/bin/python results/SquareAssembly-v0/critic_warmup/mechanism.py runs/s46/rl_24k_s0 runs/s55/warmup
"""

import argparse
from pathlib import Path

import numpy as np
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator


def scalars(events: Path, tag: str) -> dict[int, float]:
    accumulator = EventAccumulator(str(events), size_guidance={"scalars": 0})
    accumulator.Reload()
    return {e.step: e.value for e in accumulator.Scalars(tag)} if tag in accumulator.Tags()["scalars"] else {}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("folders", nargs="+", type=Path, help="c4_variant.sh run folders (searched for tb/ events)")
    args = parser.parse_args()
    print("run, seed: updates with the actor moving (warm-up updates); explained variance over the first 3 of "
          "them | over each sixth of them; rollout success over each sixth; warm-up's first / last 3")
    for folder in args.folders:
        for events in sorted(folder.glob("logs/pac_ppo/*/tb/**/events*")):
            seed = events.relative_to(folder).parts[2].rsplit("_s", 1)[1]
            explained = scalars(events, "train/explained_variance")
            warmup = scalars(events, "train/critic_warmup")
            success = scalars(events, "rollout/success_rate")
            steps = [step for step in sorted(explained) if warmup.get(step, 0.0) == 0.0]
            warm = [explained[step] for step in sorted(explained) if warmup.get(step, 0.0) == 1.0]
            if not steps:
                print(f"{folder} s{seed}: still warming up, {len(warm)} updates")
                continue
            ev = np.array([explained[step] for step in steps])
            rollout = np.array([success[step] for step in steps if step in success])
            sixths = " ".join(f"{part.mean():.2f}" for part in np.array_split(ev, 6))
            rollout_sixths = " ".join(f"{part.mean():.2f}" for part in np.array_split(rollout, 6))
            warm_ends = f"; {np.mean(warm[:3]):.2f} / {np.mean(warm[-3:]):.2f}" if warm else ""
            print(f"{folder} s{seed}: {len(steps)} ({len(warm)}); {ev[:3].mean():.2f} | {sixths}; {rollout_sixths}"
                  + warm_ends)


if __name__ == "__main__":
    main()
