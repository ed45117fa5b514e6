"""Square's BC against its data and its pretraining length, from the evaluations on record (150 test episodes,
deterministic, limit 500; no new episodes), with PAC-ACT's final models beside the BCs they start from::

    .venv/bin/python results/SquareAssembly-v0/bc_scaling/plot.py   # -> bc_scaling.png, bc_scaling.json

Left: BC success (c0 = 10, as LeRobot runs it) against the number of demonstrations at 6,000 pretraining steps
(../demonstrations_600/). Right: the 600-demonstration BC against its pretraining steps (the cosine over all of
them, training seed 0; the other 6,000- and 24,000-step seeds and session 31's 12,000-step build as open markers)
executing c0 = 10, 4 or 2 actions per chunk, and PAC-ACT's final models at c = 4 (mean ± std over training seeds)
from the 12,000-, 24,000- and (session 48) 36,000-step BCs, and (session 49, open) from the 24,000-step BC of
pretraining seed 1 and (session 51, open, further right) from that BC rebuilt and from the seed-2 BC (session 52:
and from seed 0 rebuilt). Session 50's 24,000-step BCs (../bc_levers/rebuild.json: seed 1 rebuilt on a fresh
machine, seed 2; session 52's seed 0 rebuilt) are open markers too.
"""

import json
from pathlib import Path
from statistics import mean, pstdev

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

SQUARE = Path(__file__).parents[1]
OUT = Path(__file__).parent


def load(folder: Path) -> dict:
    return json.loads((folder / "summary.json").read_text())


def collect() -> dict:
    demos, bc12, ref, horizon, levers, demo = (load(SQUARE / name) for name in (
        "demonstrations_600", "bc600_12k", "c4_4.8e4", "execution_horizon", "bc_levers", ""))
    by_demos = {int(key.split()[0]): value for key, value in demos["bc_success_by_demonstrations"].items()}
    steps = {6_000: {"c0=10": demos["bc_success"]}, 12_000: {"c0=10": ref["bc_success"], "c4": ref["bc_c4_success"],
                                                            "c2": horizon["test"]["BC c2"]}}
    pairs = (("c0=10", "test_c10"), ("c4", "test_c4"), ("c2", "test_c2"))
    for variant, n in (("24k", 24_000), ("36k", 36_000)):
        row = levers["variants"].get(variant, {})
        steps[n] = {label: row[key] / 150 for label, key in pairs if key in row}
    seed_1 = bc12["bc_test_success"]["6000 steps, seed 1 (runs/s31/bc600_s1)"]
    others = {"6,000 steps, training seed 1": [6_000, {"c0=10": seed_1}],
              "12,000 steps, session 31's build": [12_000, {"c0=10": bc12["bc_success"]}]}
    rebuild = json.loads((SQUARE / "bc_levers" / "rebuild.json").read_text())  # session 50, a fresh machine

    def rebuilt(bc: str) -> dict[str, int]:  # rebuild.json's success counts of one BC
        return {key: rebuild[bc][key]["successes"] for _, key in pairs if key in rebuild[bc]}

    for name, counts in (("24,000 steps, training seed 1", levers["variants"]["24k_s1"]),  # run.sh 24k 1
                         ("24,000 steps, training seed 1 rebuilt (session 50)", rebuilt("rebuilt_bc_seed_1")),
                         ("24,000 steps, training seed 2 (session 50)", rebuilt("bc_seed_2"))):
        others[name] = [24_000, {label: counts[key] / 150 for label, key in pairs if key in counts}]
    if "rebuilt_bc_seed_0" in rebuild:  # session 52: the preset's seed 0 rebuilt on a later machine
        counts = rebuilt("rebuilt_bc_seed_0")
        others["24,000 steps, training seed 0 rebuilt (session 52's rule, session 54)"] = [
            24_000, {label: counts[key] / 150 for label, key in pairs if key in counts}]
    nine = levers["pac_act"]["24k c4 (rl.sh)"]["control_nine_models"]["success"]
    final = list(demo["final_success"].values())
    pac_act = {12_000: [mean(nine), pstdev(nine), len(nine)], 24_000: [mean(final), pstdev(final), len(final)]}

    def final_rates(runs: dict) -> list[float]:  # the final models of training seeds 22 / 32 / 42 of an rl.sh run
        return [runs[seed]["success"] for seed in ("22", "32", "42") if seed in runs]

    def stored(key: str) -> dict:  # an rl.sh run's final models in summary.json
        return levers["pac_act"].get(key, {}).get("final", {})

    if rates := final_rates(stored("36k c4 (rl.sh, session 48)")):  # session 48: the same zoo section from the 36k BC
        pac_act[36_000] = [mean(rates), pstdev(rates), len(rates)]
    pac_act_others = {}
    if rates := final_rates(stored("24k seed 1 c4 (rl.sh, session 49)")):  # session 49: from the 24k BC of seed 1
        pac_act_others["24,000 steps, training seed 1"] = [24_000, mean(rates), pstdev(rates), len(rates)]
    for name, key in (("24,000 steps, training seed 1 rebuilt", "pac_act_from_rebuilt_bc"),  # session 51
                      ("24,000 steps, training seed 2", "pac_act_from_seed_2_bc"),
                      ("24,000 steps, training seed 0 rebuilt", "pac_act_from_rebuilt_seed_0_bc")):  # session 52
        if rates := final_rates(rebuild.get(key, {}).get("final", {})):
            pac_act_others[name] = [24_000, mean(rates), pstdev(rates), len(rates)]
    return {"bc_by_demonstrations_6000_steps": by_demos, "bc_by_steps_600_demonstrations": steps,
            "bc_other_runs": others, "pac_act_c4_final_by_bc_steps": pac_act,
            "pac_act_c4_final_other_bcs": pac_act_others,
            "sources": ["../demonstrations_600", "../bc600_12k", "../c4_4.8e4", "../execution_horizon",
                        "../bc_levers", "../bc_levers/rebuild.json", "../summary.json (the demo_24k report)"]}


def plot(data: dict) -> None:
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    demos = data["bc_by_demonstrations_6000_steps"]
    left.plot(list(demos), [100 * v for v in demos.values()], "o-", color="tab:gray", label="BC, c0 = 10")
    left.set(xlabel="demonstrations", ylabel="test success (%)", title="6,000 pretraining steps", ylim=(0, 100))
    left.legend(loc="lower right")
    steps = data["bc_by_steps_600_demonstrations"]
    for label, color, legend in (("c0=10", "tab:gray", "c0 = 10"), ("c4", "tab:blue", "c = 4"),
                                 ("c2", "tab:green", "c = 2")):
        xs = [n for n in steps if label in steps[n]]
        right.plot(xs, [100 * steps[n][label] for n in xs], "o-", color=color, label=f"BC executing {legend}")
    colors = {"c0=10": "tab:gray", "c4": "tab:blue", "c2": "tab:green"}
    for n, values in data["bc_other_runs"].values():
        for label, value in values.items():
            right.plot(n, 100 * value, "o", mfc="none", color=colors[label])
    pac = data["pac_act_c4_final_by_bc_steps"]
    right.errorbar(list(pac), [100 * v[0] for v in pac.values()], yerr=[100 * v[1] for v in pac.values()], fmt="s",
                   color="tab:red", capsize=4, label="PAC-ACT final models (c = 4), mean ± std")
    for i, (n, value, std, _) in enumerate(data["pac_act_c4_final_other_bcs"].values()):  # beside seed 0's, open
        right.errorbar(n + 800 * (i + 1), 100 * value, yerr=100 * std, fmt="s", mfc="none", color="tab:red", capsize=4)
    right.set(xlabel="BC pretraining steps (600 demonstrations)", title="600 demonstrations")
    right.legend(loc="lower right", fontsize=8)
    fig.suptitle("SquareAssembly-v0: BC and PAC-ACT, 150 test episodes")
    fig.tight_layout()
    fig.savefig(OUT / "bc_scaling.png", dpi=110)


def main() -> None:
    data = collect()
    (OUT / "bc_scaling.json").write_text(json.dumps(data, indent=1) + "\n")
    plot(data)
    print(json.dumps(data, indent=1))


if __name__ == "__main__":
    main()
