#!/usr/bin/env python3
"""The learning curve of the CPU reproduction: Avg-all gap against training instances for each
strategy, every seed a dot and the mean a line, from the committed results directories of the
1x / 4x / 16x sweeps (their results.csv: one gap per point and dataset). Writes curve.csv (per
strategy and budget: seeds, mean, std, and each strategy's difference to PRE, absolute and as a
share of PRE's gap) and, where matplotlib is installed, curve.png.

    scripts/plot_curve.py results/cpu_mtpomo:20480 results/cpu_mtpomo_4x:81920 \\
        results/cpu_mtpomo_16x:327680 --strategies pre fge carm --out results/curve
"""
import argparse
import csv
import math
import os
import sys
from collections import defaultdict


def point_averages(results_csv, strategies):
    """strategy -> seed -> mean gap over the point's datasets (finished points only)."""
    gaps = defaultdict(list)
    with open(results_csv, newline="") as f:
        for r in csv.DictReader(f):
            if r["status"] == "done" and r["model.strategy"] in strategies and r["gap_pct"] != "":
                gaps[(r["model.strategy"], r["seed"])].append(float(r["gap_pct"]))
    out = defaultdict(dict)
    for (strategy, seed), values in gaps.items():
        out[strategy][seed] = sum(values) / len(values)
    return out


def mean_std(values):
    m = sum(values) / len(values)
    s = math.sqrt(sum((v - m) ** 2 for v in values) / (len(values) - 1)) if len(values) > 1 else 0.0
    return m, s


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("budgets", nargs="+", help="RESULTS_DIR:TRAINING_INSTANCES")
    ap.add_argument("--strategies", nargs="+", default=["pre", "fge", "carm"])
    ap.add_argument("--baseline", default="pre")
    ap.add_argument("--out", required=True, help="prefix of OUT.csv and OUT.png")
    args = ap.parse_args()

    curve = []  # (instances, strategy, {seed: avg})
    for spec in args.budgets:
        path, _, instances = spec.rpartition(":")
        results = os.path.join(path, "results.csv")
        if not os.path.exists(results):
            print(f"{results}: not there yet; budget left out", file=sys.stderr)
            continue
        for strategy, seeds in point_averages(results, args.strategies).items():
            curve.append((int(instances), strategy, seeds))
    curve.sort(key=lambda c: (c[0], args.strategies.index(c[1])))

    base = {n: mean_std(list(s.values()))[0] for n, st, s in curve if st == args.baseline}
    with open(args.out + ".csv.tmp", "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(["training_instances", "strategy", "seeds", "avg_all_mean", "avg_all_std", "delta_vs_" + args.baseline,
                    "relative_delta_pct"])
        for n, strategy, seeds in curve:
            m, s = mean_std(list(seeds.values()))
            d = m - base[n] if n in base else float("nan")
            rel = 100.0 * d / base[n] if n in base else float("nan")
            w.writerow([n, strategy, len(seeds), f"{m:.4f}", f"{s:.4f}", f"{d:.4f}", f"{rel:.2f}"])
    os.replace(args.out + ".csv.tmp", args.out + ".csv")
    print(f"wrote {args.out}.csv")

    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("plot_curve.py: matplotlib is not installed (Debian: python3-matplotlib); curve.png not drawn", file=sys.stderr)
        return 0
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for i, strategy in enumerate(args.strategies):
        pts = [(n, s) for n, st, s in curve if st == strategy]
        if not pts:
            continue
        color = f"C{i}"
        xs = [n for n, _ in pts]
        ms = [mean_std(list(s.values())) for _, s in pts]
        ax.errorbar(xs, [m for m, _ in ms], yerr=[sd for _, sd in ms], color=color, marker="o", capsize=3, label=strategy.upper())
        for n, s in pts:
            ax.scatter([n] * len(s), list(s.values()), color=color, s=10, alpha=0.5)
    ax.set_xscale("log")
    ax.set_xlabel("training instances (N = 50)")
    ax.set_ylabel("Avg gap over 16 variants (%)")
    ax.set_title("MTPOMO learning curve: mean ± std over seeds (dots: seeds)")
    ax.grid(alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.out + ".png", dpi=120)
    print(f"wrote {args.out}.png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
