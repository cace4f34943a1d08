#!/usr/bin/env python3
"""The table of nco-solve against PyVRP on the RouteFinder test sets (docs/SOLVER.md), from the
files scripts/solver_vs_pyvrp.sh writes and nothing else:

    scripts/solver_summary.py results/solver_pyvrp [--targets 5:0.1,20:0.0] [--plot gaps.png]

One row per dataset (variant and N): the method that solved it and the commit of its binaries (from
the solution's metadata and the build's provenance note), then per time limit T three cells: the mean per-instance gap to
PyVRP over every instance, the mean gap over the instances whose PyVRP tour the env accepts, and
how many of nco's tours the env accepts (from nco-check of the written tours; nco-solve replays
every tour itself, so anything but all of them is a bug). The first gap is nco's env cost against
the published cost, which PyVRP computed on distances scaled by 1000 and rounded to integers (on
these files 0.01 % or so above the same tour's float32 length); the second compares like with like:
nco's env cost against the env's cost of the PyVRP tour.
A dataset not yet run at a time limit shows "-", and so does one that DIR/datasets.txt (the suites'
datasets, as the benchmark script lists them) names but nothing has run yet: the closing lines
count every listed dataset. --targets marks each cell against the issue's
target at that time limit (at most +0.1 % at 5 s, at most 0.0 % at 20 s): the closing lines count
the cells that meet it. --plot draws the same cells as bars, one panel per N (needs matplotlib,
Debian: python3-matplotlib; the table is printed without it).
"""
import argparse
import csv
import json
import math
import os
import re
import sys

VARIANT_ORDER = ["CVRP", "OVRP", "VRPB", "VRPL", "VRPTW", "OVRPTW", "OVRPB", "OVRPL", "VRPBL", "VRPBTW", "VRPLTW",
                 "OVRPBL", "OVRPBTW", "OVRPLTW", "VRPBLTW", "OVRPBLTW", "VRPMB", "OVRPMB", "VRPMBL", "VRPMBTW",
                 "OVRPMBL", "OVRPMBTW", "VRPMBLTW", "OVRPMBLTW"]


def read_rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def dataset_key(name):
    m = re.fullmatch(r"([A-Z]+)(\d+)", name)
    if not m:
        return (99, 0, name)
    variant, size = m.group(1), int(m.group(2))
    return (size, VARIANT_ORDER.index(variant) if variant in VARIANT_ORDER else 98, name)


def mean(values):
    return sum(values) / len(values) if values else float("nan")


def cell(root, t, name, refs):
    """(gap all, gap over accepted references, feasible count, instances, mean seconds) or None.
    refs: per instance index, (the env accepts the PyVRP tour, the env's cost of that tour)."""
    per_instance = os.path.join(root, f"t{t}", f"{name}.csv")
    check = os.path.join(root, f"t{t}", f"check_{name}.csv")
    if not (os.path.exists(per_instance) and os.path.exists(check)):
        return None
    rows = read_rows(per_instance)
    checked = {int(r["index"]): r["feasible"] == "1" for r in read_rows(check)}
    gaps = {int(r["index"]): float(r["gap_pct"]) for r in rows}
    missing = set(gaps) - set(checked)
    if missing:
        sys.exit(f"{check}: no verdict for instances {sorted(missing)[:5]} of {per_instance}")
    unknown = set(gaps) - set(refs)
    if unknown:
        sys.exit(f"references/check_{name}.csv: no verdict for instances {sorted(unknown)[:5]}")
    costs = {int(r["index"]): float(r["cost"]) for r in rows}
    on_accepted = [100.0 * (costs[i] - refs[i][1]) / refs[i][1] for i in gaps if refs[i][0]]
    return (mean(list(gaps.values())), mean(on_accepted), sum(checked.values()), len(rows),
            mean([float(r["seconds"]) for r in rows]))


def made_by(root, t, name):
    """'method (commit)' of a dataset's run at T s, or None if it has not run."""
    meta = os.path.join(root, f"t{t}", f"{name}.npz.meta.json")
    if not os.path.exists(meta):
        return None
    with open(meta) as f:
        method = json.load(f).get("methods_used", "?")
    provenance = os.path.join(root, f"t{t}", f"{name}.provenance.txt")
    commit = "?"
    if os.path.exists(provenance):
        with open(provenance) as f:
            m = re.search(r"commit ([0-9a-f]{7})", f.read())
        commit = m.group(1) if m else "?"
    return f"{method} ({commit})"


def worst(c):
    """The larger of a cell's two gaps (the gap over accepted references when there are any)."""
    return c[0] if math.isnan(c[1]) else max(c[0], c[1])


def target_of(targets, t):
    return next((v for k, v in targets.items() if float(k) == float(t)), None)


def plot(path, times, names, cells, targets):
    """Bars of both gaps per dataset and time limit, one panel per N, the targets as lines."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    sizes = sorted({dataset_key(n)[0] for n in names})
    fig, axes = plt.subplots(len(sizes), 1, figsize=(14, 4.2 * len(sizes)), squeeze=False)
    series = [(t, k, f"{t} s, {'all' if k == 0 else 'accepted refs'}") for t in times for k in (0, 1)]
    width = 0.8 / len(series)
    for ax, size in zip(axes[:, 0], sizes):
        row = [n for n in names if dataset_key(n)[0] == size]
        for s, (t, k, label) in enumerate(series):
            xs = [i + (s - (len(series) - 1) / 2) * width for i in range(len(row))]
            ys = [cells[(t, n)][k] if cells[(t, n)] else float("nan") for n in row]
            ax.bar(xs, ys, width, label=label, hatch="" if k == 0 else "//", color=f"C{times.index(t)}",
                   alpha=1.0 if k == 0 else 0.55)
        for t in times:
            limit = target_of(targets, t)
            if limit is not None:
                ax.axhline(limit, color=f"C{times.index(t)}", linestyle="--", linewidth=1)
        ax.axhline(0.0, color="black", linewidth=0.6)
        ax.set_xticks(range(len(row)))
        ax.set_xticklabels([re.sub(r"\d+$", "", n) for n in row], rotation=60, ha="right", fontsize=8)
        ax.set_ylabel("gap to PyVRP, %")
        ax.set_title(f"nco-solve against PyVRP, N = {size} (dashed: the target at each time limit)")
        ax.legend(fontsize=8, ncol=len(series))
    fig.tight_layout()
    tmp = path + ".tmp.png"
    fig.savefig(tmp, dpi=110)
    os.replace(tmp, path)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("root")
    parser.add_argument("--targets", default="5:0.1,20:0.0", help="T:gap pairs, the largest mean gap allowed at T s")
    parser.add_argument("--plot", help="also draw the gaps as bars into this PNG")
    args = parser.parse_args()
    targets = {t: float(g) for t, g in (pair.split(":") for pair in args.targets.split(",") if pair)}
    times = sorted((d[1:] for d in os.listdir(args.root) if re.fullmatch(r"t[0-9.]+", d)), key=float)
    refs_dir = os.path.join(args.root, "references")
    checked = {f[len("check_"):-len(".csv")] for f in os.listdir(refs_dir) if f.startswith("check_")}
    # The suites' datasets as the benchmark script listed them, so that those not run yet count.
    listed_path = os.path.join(args.root, "datasets.txt")
    listed = set()
    if os.path.exists(listed_path):
        with open(listed_path) as f:
            listed = {line.strip() for line in f if line.strip()}
    names = sorted(checked | listed, key=dataset_key)
    refs = {n: {int(r["index"]): (r["feasible"] == "1", float(r["cost"]))
                for r in read_rows(os.path.join(refs_dir, f"check_{n}.csv"))} if n in checked else {} for n in names}
    cells = {(t, n): cell(args.root, t, n, refs[n]) for t in times for n in names}

    header = ["dataset", "method (commit)", "PyVRP tours the env accepts"]
    for t in times:
        header += [f"{t} s: gap, all", f"{t} s: gap, accepted refs", f"{t} s: nco feasible"]
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for n in names:
        made = [m for m in (made_by(args.root, t, n) for t in times) if m]
        accepted_refs = f"{sum(ok for ok, _ in refs[n].values())} / {len(refs[n])}" if refs[n] else "-"
        row = [n, "; ".join(dict.fromkeys(made)) or "-", accepted_refs]
        for t in times:
            c = cells[(t, n)]
            if c is None:
                row += ["-", "-", "-"]
                continue
            gap_all, gap_accepted, feasible, count, _ = c
            limit = target_of(targets, t)
            mark = " ✗" if limit is not None and worst(c) > limit else ""
            accepted = "none accepted" if math.isnan(gap_accepted) else f"{gap_accepted:+.3f} %"
            row += [f"{gap_all:+.3f} %{mark}", accepted, f"{feasible} / {count}"]
        print("| " + " | ".join(row) + " |")
    print()
    for t in times:
        run = [c for (tt, _), c in cells.items() if tt == t and c]
        measured = f"{mean([c[4] for c in run]):.2f} s" if run else "-"
        line = f"{t} s per instance (CPU clock; measured {measured}): {len(run)} of {len(names)} datasets run"
        limit = target_of(targets, t)
        if limit is not None:
            met = sum(worst(c) <= limit for c in run)
            line += f"; target at most {limit:+.1f} % on both gaps: met on {met} of {len(run)}"
            # Where the env refuses published tours the gap over all instances has a floor above
            # zero (nco returns only tours the env accepts), so the accepted references' gap alone
            # is counted too.
            met_accepted = sum(not math.isnan(c[1]) and c[1] <= limit for c in run)
            line += f", on the accepted references' gap on {met_accepted} of {len(run)}"
        print(line + ".")
    if args.plot:
        plot(args.plot, times, names, cells, targets)


if __name__ == "__main__":
    main()
