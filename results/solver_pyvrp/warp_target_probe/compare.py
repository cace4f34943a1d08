"""The warp-target probe's table, from the files here alone:  /usr/bin/python3 compare.py
Per dataset and way: the mean gap to the published PyVRP cost over every instance, and over the
instances whose PyVRP tour the env accepts against the env's own cost of that tour
(check_ref_*.csv); then, per way other than base, how many instances it made cheaper / dearer than
base (by more than 1e-6 relative)."""
import csv, glob, os, re, sys

here = os.path.dirname(os.path.abspath(__file__))
ways = ["base", "wt43", "wt65"]


def costs(path):
    with open(path) as f:
        return {int(r["index"]): (float(r["cost"]), float(r["gap_pct"])) for r in csv.DictReader(f)}


def accepted_costs(path):
    with open(path) as f:
        return {int(r["index"]): float(r["cost"]) for r in csv.DictReader(f) if r["feasible"] in ("1", "true", "True")}


datasets = sorted({os.path.basename(p)[: -len("_base.csv")] for p in glob.glob(os.path.join(here, "*_base.csv"))},
                  key=lambda d: (int(re.search(r"\d+$", d).group()), d))  # N = 50 first
present = [w for w in ways if all(os.path.exists(os.path.join(here, f"{d}_{w}.csv")) for d in datasets)]
if not datasets or "base" not in present:
    sys.exit("no complete base run here")
head = ["dataset", "accepted refs"] + [f"{w}: gap all / accepted" for w in present] + [f"{w} cheaper / dearer" for w in present[1:]]
print("| " + " | ".join(head) + " |")
print("|" + "---|" * len(head))
for d in datasets:
    runs = {w: costs(os.path.join(here, f"{d}_{w}.csv")) for w in present}
    accepted = accepted_costs(os.path.join(here, f"check_ref_{d}.csv"))
    cells = [d, f"{sum(i in accepted for i in runs['base'])} of {len(runs['base'])}"]
    for w in present:
        r = runs[w]
        over_all = sum(g for _, g in r.values()) / len(r)
        acc = [100 * (c / accepted[i] - 1) for i, (c, _) in r.items() if i in accepted]
        cells.append(f"{over_all:+.3f} % / {sum(acc) / len(acc):+.3f} %")
    for w in present[1:]:
        b, r = runs["base"], runs[w]
        cheaper = sum(r[i][0] < b[i][0] * (1 - 1e-6) for i in b)
        dearer = sum(r[i][0] > b[i][0] * (1 + 1e-6) for i in b)
        cells.append(f"{cheaper} / {dearer}")
    print("| " + " | ".join(cells) + " |")
