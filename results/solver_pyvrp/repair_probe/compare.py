"""Mean gap to PyVRP per dataset and repair rule, from the CSVs here alone:
    /usr/bin/python3 compare.py
Gap, all: to the published cost, every instance; accepted refs: to the env's cost of the PyVRP tour
(check_ref_*.csv), over the instances whose tour the env accepts. The last column: SISR on the same
instances in ../hgs_sisr_ecbc2c6/ (binaries of ecbc2c6, whose SISR is the same code; another hour),
where that probe ran the dataset."""
import csv, glob, os

here = os.path.dirname(os.path.abspath(__file__))
configs = ["base", "escalate", "target43"]
# Run afterwards, in another hour: a column where every dataset has it.
if all(os.path.exists(p.replace("_base.csv", "_escalate_t43.csv")) for p in glob.glob(os.path.join(here, "*_base.csv"))):
    configs.append("escalate_t43")

def rows(path):
    return {int(r["index"]): r for r in csv.DictReader(open(path))}

names = sorted({os.path.basename(p).rsplit("_", 1)[0] for p in glob.glob(os.path.join(here, "*_base.csv"))})
print("| dataset | accepted refs | " + " | ".join(f"{c}: gap all / accepted" for c in configs) + " | escalate cheaper / dearer than base | SISR (ecbc2c6 probe): gap all / accepted |")
print("|---|---|" + "---|" * len(configs) + "---|---|")
for name in names:
    runs = {c: rows(os.path.join(here, f"{name}_{c}.csv")) for c in configs if os.path.exists(os.path.join(here, f"{name}_{c}.csv"))}
    if len(runs) < len(configs):
        continue
    ref_path = os.path.join(here, f"check_ref_{name}.csv")
    accepted = {}
    if os.path.exists(ref_path):
        for r in csv.DictReader(open(ref_path)):
            if r["feasible"] in ("1", "true", "True"):
                accepted[int(r["index"])] = float(r["cost"])
    sisr_path = os.path.join(here, "..", "hgs_sisr_ecbc2c6", f"{name}_sisr.csv")
    if os.path.exists(sisr_path):
        runs["sisr"] = {i: r for i, r in rows(sisr_path).items() if i in runs["base"]}
    cells = []
    for c in configs + (["sisr"] if "sisr" in runs else []):
        rr = runs[c]
        all_gap = sum(float(r["gap_pct"]) for r in rr.values()) / len(rr)
        acc = [100 * (float(rr[i]["cost"]) / accepted[i] - 1) for i in rr if i in accepted]
        cells.append(f"{all_gap:+.3f} % / " + (f"{sum(acc) / len(acc):+.3f} %" if acc else "–"))
    b, e = runs["base"], runs["escalate"]
    cheaper = sum(float(e[i]["cost"]) < float(b[i]["cost"]) * (1 - 1e-6) for i in b)
    dearer = sum(float(e[i]["cost"]) > float(b[i]["cost"]) * (1 + 1e-6) for i in b)
    sisr_cell = cells.pop() if "sisr" in runs else "–"
    print(f"| {name} | {len(accepted)} of {len(b)} | " + " | ".join(cells) + f" | {cheaper} / {dearer} | {sisr_cell} |")
