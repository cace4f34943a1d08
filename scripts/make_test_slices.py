#!/usr/bin/env python3
"""Copies small slices of the published MVMoE datasets into tests/data/mvmoe/ (a developer tool,
not needed to build or test). Each slice keeps the official pickle layout: the first K records of
an instance file or of a reference-solution file. Needs numpy (the solution files hold numpy
float64 costs).

    /usr/bin/python3 scripts/make_test_slices.py ../shared/data/mvmoe tests/data/mvmoe 20
"""
import os
import pickle
import sys

VARIANTS = ["CVRP", "OVRP", "VRPB", "VRPL", "VRPTW", "OVRPTW", "OVRPB", "OVRPL", "VRPBL", "VRPBTW",
            "VRPLTW", "OVRPBL", "OVRPBTW", "OVRPLTW", "VRPBLTW", "OVRPBLTW"]


def copy_slice(src, dst, k):
    with open(src, "rb") as f:
        records = pickle.load(f)
    with open(dst, "wb") as f:
        pickle.dump(records[:k], f, protocol=pickle.HIGHEST_PROTOCOL)


def main(src_root, dst_root, k):
    for v in VARIANTS:
        low = v.lower()
        os.makedirs(os.path.join(dst_root, v), exist_ok=True)
        names = [f"{low}50_uniform.pkl", f"or_tools_200s_{low}50_uniform.pkl"]
        if v in ("CVRP", "VRPTW"):
            names.append(f"hgs_{low}50_uniform.pkl")
        for name in names:
            copy_slice(os.path.join(src_root, v, name), os.path.join(dst_root, v, name), k)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], int(sys.argv[3]))
