#!/usr/bin/env python3
"""Copies small slices of the published datasets into tests/data/ (a developer tool, not needed to
build or test). Each slice keeps the official layout: the first K records of an instance file or
of a reference-solution file. Needs numpy (the solution files hold numpy float64 costs).

    /usr/bin/python3 scripts/make_test_slices.py ../shared/data/mvmoe tests/data/mvmoe 20
    /usr/bin/python3 scripts/make_test_slices.py --routefinder ../shared/data/routefinder tests/data/routefinder 20 \
        cvrp vrptw vrpl ovrpmbltw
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


def routefinder_slices(src_root, dst_root, k, variants):
    """The first K instances of `<v>/test/50.npz` and of its PyVRP solutions, every array whose first
    dimension is the instance count cut to K (the solutions' scalar `time` kept as it is)."""
    import numpy as np
    for v in variants:
        os.makedirs(os.path.join(dst_root, v, "test"), exist_ok=True)
        for name in ("50.npz", "50_sol_pyvrp.npz"):
            src = np.load(os.path.join(src_root, v, "test", name))
            count = src["locs"].shape[0] if "locs" in src else src["costs"].shape[0]
            arrays = {key: (src[key][:k] if src[key].ndim > 0 and src[key].shape[0] == count else src[key]) for key in src.files}
            np.savez(os.path.join(dst_root, v, "test", name), **arrays)


if __name__ == "__main__":
    if sys.argv[1] == "--routefinder":
        routefinder_slices(sys.argv[2], sys.argv[3], int(sys.argv[4]), sys.argv[5:])
    else:
        main(sys.argv[1], sys.argv[2], int(sys.argv[3]))
