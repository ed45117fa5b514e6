"""Session 45: run.sh's rule for switching the zoo cpu section to β1 = 0, on the final models' test success::

    .venv/bin/python results/SquareAssembly-v0/beta1_0_c4_run2/switch_rule.py

β1 = 3: the nine models of the BC runs/c4_48k/act at 2.4·10⁴ chunks, seeds 22 / 32 / 42 of three runs (../c4_4.8e4's
checkpoints, ../../reproduce's cpu run, and ../demo_c4, whose run folder is gone: its figures from its README).
β1 = 0: ../beta1_0_c4 (seeds 22 / 32 / 42) and this run (seeds 52 / 62 / 72).
Standard deviations over models as the project reports them (population, numpy.std).
"""

import sys
from pathlib import Path
from statistics import mean, pstdev

from scipy.stats import ttest_ind

sys.path.insert(0, str(Path(__file__).parents[3] / "benchmarks"))
from paired_success import success_rate  # noqa: E402

DEMO_C4 = [123 / 150, 122 / 150, 126 / 150]  # ../demo_c4/README.md: 82.0 / 81.3 / 84.0%


def main() -> None:
    beta1_3 = [success_rate(f"runs/c4_48k/eval_24k_s{s}.json") for s in (22, 32, 42)]
    beta1_3 += [success_rate(f"runs/reproduce_cpu/tasks/SquareAssembly-v0/eval_final_s{s}.json") for s in (22, 32, 42)]
    beta1_3 += DEMO_C4
    first = [success_rate(f"runs/s44/beta1_0/eval_final_s{s}.json") for s in (22, 32, 42)]
    second = [success_rate(f"runs/s45/beta1_0_run2/eval_final_s{s}.json") for s in (52, 62, 72)]
    test = ttest_ind(first + second, beta1_3, equal_var=False)
    groups = {"beta1 3 (9 models)": beta1_3, "beta1 0, first run": first, "beta1 0, second run": second,
              "beta1 0 (6 models)": first + second}
    for name, values in groups.items():
        print(f"{name:22s} {mean(values):.1%} ± {pstdev(values):.1%}  ({' / '.join(f'{v:.1%}' for v in values)})")
    print(f"Welch t-test, 6 beta1 0 models against 9 beta1 3 models: t {test.statistic:.2f}, p {test.pvalue:.3f}")
    switch = mean(second) > mean(beta1_3) and mean(first + second) > mean(beta1_3) and test.pvalue < 0.05
    print(f"rule: the second run's mean above {mean(beta1_3):.1%} and p < 0.05 -> {'switch' if switch else 'keep 3.0'}")


if __name__ == "__main__":
    main()
