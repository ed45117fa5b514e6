"""Paired comparison of two evaluations on the same test episodes: wins / losses and the exact two-sided McNemar p.

    python benchmarks/paired_success.py runs/exp/Square5/eval_bc.json runs/exp/Square5/eval_final_s22.json

Each file is an ``EvaluationResult`` as ``pacact demo`` writes it (``eval_*.json``: ``episodes`` with ``seed`` and
``success``) or the ``results.json`` of a one-policy ``pacact eval`` (its ``per_episode``); the two must hold the
same reset seeds.
"""

import argparse
import json
from math import comb
from pathlib import Path


def successes(path: str | Path) -> dict[int, bool]:
    data = json.load(open(path))
    if not isinstance(data.get("episodes"), list):  # pacact eval's results.json: {policy: {..., "per_episode"}}
        if len(data) != 1:
            raise ValueError(f"{path} holds {len(data)} policies ({', '.join(data)}); pass a one-policy evaluation")
        (data,) = data.values()
        data = {"episodes": data["per_episode"]}
    return {episode["seed"]: bool(episode["success"]) for episode in data["episodes"]}


def mcnemar_p(wins: int, losses: int) -> float:
    """Exact two-sided McNemar test: the discordant pairs as a binomial(n, 1/2)."""
    n = wins + losses
    return min(1.0, 2 * sum(comb(n, i) for i in range(min(wins, losses) + 1)) / 2**n) if n else 1.0


def success_rate(path: str | Path) -> float:
    episodes = successes(path)
    return sum(episodes.values()) / len(episodes)


def stage_seconds(wall_txt: str | Path) -> dict[str, float]:
    """The ``WALL <stage> <seconds> s`` lines a results script appends to its ``wall.txt``, as stage -> seconds."""
    return {line.split()[1]: float(line.split()[2]) for line in Path(wall_txt).read_text().splitlines()}


def paired(baseline: str | Path, other: str | Path) -> dict[str, float]:
    """Wins (``other`` succeeds where ``baseline`` fails), losses and the exact McNemar p of two evaluations.

    :raises ValueError: when the two hold different test episodes.
    """
    base, new = successes(baseline), successes(other)
    if new.keys() != base.keys():
        raise ValueError(f"{other} and {baseline} hold different test episodes")
    return paired_episodes(base, new)


def paired_episodes(base: dict[int, bool], new: dict[int, bool]) -> dict[str, float]:
    """:func:`paired` on two reset seed -> success maps of the same episodes."""
    wins = sum(new[k] and not base[k] for k in base)
    losses = sum(base[k] and not new[k] for k in base)
    return {"wins": wins, "losses": losses, "p": mcnemar_p(wins, losses)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("baseline")
    parser.add_argument("others", nargs="+")
    args = parser.parse_args()
    base = successes(args.baseline)
    for path in args.others:
        try:
            result = paired(args.baseline, path)
        except ValueError as err:
            raise SystemExit(str(err)) from err
        other = successes(path)
        print(f"{path}: {sum(other.values())}/{len(other)} vs {sum(base.values())}/{len(base)}; "
              f"wins {result['wins']}, losses {result['losses']}, exact McNemar p = {result['p']:.3f}")


if __name__ == "__main__":
    main()
