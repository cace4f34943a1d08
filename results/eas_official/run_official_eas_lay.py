#!/usr/bin/env python3
"""EAS-Lay by the official SGBS+EAS code (yd-kwon/SGBS, CVRP/3_SGBS+EAS), pure EAS: its tester's
`_run_eas` for a number of iterations and no beam search, on CPU with one thread, with the weights of
an nco POMO model exported by `nco-import --to official`, on instances of an MVMoE-format CVRP .pkl.
Writes one CSV row per instance: the best incumbent over the 8 augmentations.

    SGBS_DIR=/path/to/SGBS run_official_eas_lay.py --checkpoint pomo_official.pt --data cvrp50_uniform.pkl \
        --heads 4 --num 100 --iterations 50 --batch 10 --seed 1 --out official_eas_lay.csv

Nothing of the official code is copied here: its modules are imported from SGBS_DIR.
"""
import argparse
import os
import pickle
import sys
import time

import torch

from official_pomo import load_exported_pomo, read_cvrp_records, write_costs


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--checkpoint", required=True)
    ap.add_argument("--data", required=True)
    ap.add_argument("--num", type=int, default=100)
    ap.add_argument("--offset", type=int, default=0)
    ap.add_argument("--iterations", type=int, default=200)
    ap.add_argument("--batch", type=int, default=10, help="instances per EAS batch (eas_batch_size)")
    ap.add_argument("--lr", type=float, default=0.0041)
    ap.add_argument("--lam", type=float, default=0.01, help="lambda (the SGBS+EAS code's default)")
    ap.add_argument("--heads", type=int, default=8)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", required=True)
    args = ap.parse_args()

    sgbs = os.environ.get("SGBS_DIR")
    if not sgbs:
        sys.exit("set SGBS_DIR to a checkout of yd-kwon/SGBS")
    code = os.path.join(sgbs, "CVRP", "3_SGBS+EAS")
    sys.path[:0] = [code, os.path.join(sgbs, "CVRP"), sgbs]
    torch.set_num_threads(1)
    torch.manual_seed(args.seed)
    from CVRPTester import CVRPTester  # noqa: E402  (the official tester)

    state, model_params = load_exported_pomo(args.checkpoint, args.heads)
    flat = read_cvrp_records(args.data)
    n = len(flat[0][1])
    work = os.path.abspath(os.path.dirname(args.out) or ".")
    data = os.path.join(work, "instances.tmp.pkl")
    with open(data, "wb") as f:
        pickle.dump(flat, f)
    link = os.path.join(work, "checkpoint-0.pt")
    torch.save({"model_state_dict": state}, link)
    cwd = os.getcwd()
    tester = CVRPTester(
        env_params={"problem_size": n, "pomo_size": n},
        model_params=model_params,
        run_params={"use_cuda": False, "cuda_device_num": 0, "model_load": {"path": work, "epoch": 0},
                    "test_data_load": {"enable": True, "filename": data, "index_begin": args.offset},
                    "num_episodes": args.num, "solution_max_length": 2 * (n + 1) + 4, "num_eas_sgbs_loop": 1,
                    "lr": args.lr, "lambda": args.lam, "beta": 0.0, "eas_num_iter": args.iterations,
                    "eas_batch_size": args.batch, "beam_width": 4, "rollout_per_node": 3, "sgbs_batch_size": args.batch})
    os.chdir(cwd)
    os.remove(link)
    os.remove(data)
    tester._prep_incumbent_memory_on_cpu()
    tester._prep_eas_params_memory_on_cpu()
    tester._prep_pomo_result_memory_on_cpu()
    start = time.time()
    tester._run_eas(num_iter=args.iterations)
    seconds = time.time() - start
    best = tester.all_incumbent_score.min(dim=0).values  # over the augmentations
    write_costs(args.out, args.offset, best.tolist())
    print(f"official EAS-Lay: {args.num} instances, {args.iterations} iterations, mean {best.mean().item():.6f}, "
          f"{seconds:.1f} s ({seconds / args.num:.3f} s per instance)")


if __name__ == "__main__":
    main()
