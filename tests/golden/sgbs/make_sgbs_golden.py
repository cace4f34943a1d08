#!/usr/bin/env python3
"""Golden SGBS tours from the official simulation-guided beam search (yd-kwon/SGBS, CVRP).

Runs the official tester's SGBS batch method, unchanged, on CPU with one thread, on the first
instances of an MVMoE-format CVRP .pkl file (the official CVRP code reads the same format), with
the weights of an nco POMO model exported by `nco-import --to official`. Writes, per augmented
row (augmentation-major, as both codes lay them out), the final beam's rewards and tours and the
per-instance score the official tester reports.

    SGBS_DIR=/path/to/SGBS make_sgbs_golden.py --checkpoint pomo_official.pt --data cvrp50_uniform.pkl \
        --heads 4 --num 4 --beta 4 --gamma 4 --out golden.json

Nothing of the official code is copied here: its modules are imported from SGBS_DIR/CVRP/2_SGBS.
"""
import argparse
import json
import math
import os
import sys

import torch


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--checkpoint", required=True)
    ap.add_argument("--data", required=True)
    ap.add_argument("--num", type=int, default=4)
    ap.add_argument("--offset", type=int, default=0)
    ap.add_argument("--beta", type=int, default=4)
    ap.add_argument("--gamma", type=int, default=4)
    ap.add_argument("--heads", type=int, default=8, help="attention heads (the tensors do not determine them)")
    ap.add_argument("--out", required=True)
    args = ap.parse_args()

    sgbs = os.environ.get("SGBS_DIR")
    if not sgbs:
        sys.exit("set SGBS_DIR to a checkout of yd-kwon/SGBS")
    code = os.path.join(sgbs, "CVRP", "2_SGBS")
    sys.path[:0] = [code, os.path.join(sgbs, "CVRP"), sgbs]
    torch.set_num_threads(1)
    from CVRPTester import CVRPTester  # noqa: E402  (the official tester)

    ckpt = torch.load(args.checkpoint, map_location="cpu")
    # MVMoE's layout (what nco exports for its POMO) names two encoder sub-blocks otherwise than
    # the original POMO code that SGBS builds on; the tensors are the same.
    renames = {"addAndNormalization1": "add_n_normalization_1", "addAndNormalization2": "add_n_normalization_2",
               "feedForward": "feed_forward"}
    state = {}
    for key, value in ckpt["model_state_dict"].items():
        for old, new in renames.items():
            key = key.replace("." + old + ".", "." + new + ".")
        state[key] = value
    d = state["encoder.embedding_depot.weight"].size(0)
    layers = 1 + max(int(k.split(".")[2]) for k in state if k.startswith("encoder.layers."))
    ff = state["encoder.layers.0.feed_forward.W1.weight"].size(0)
    heads = args.heads
    # MVMoE's files hold the depot as [[x, y]], the original POMO format (which SGBS reads) as
    # [x, y]; the same instances are written out in the latter.
    import pickle
    with open(args.data, "rb") as f:
        records = pickle.load(f)
    n = len(records[0][1])
    flat = [(r[0][0] if isinstance(r[0][0], (list, tuple)) else r[0], r[1], r[2], r[3]) for r in records]
    data = os.path.abspath(args.out) + ".instances.pkl"
    with open(data, "wb") as f:
        pickle.dump(flat, f)

    # The tester loads '{path}/checkpoint-{epoch}.pt'.
    work = os.path.abspath(os.path.dirname(args.out) or ".")
    link = os.path.join(work, "checkpoint-0.pt")
    torch.save({"model_state_dict": state}, link)
    tester = CVRPTester(
        env_params={"problem_size": n, "pomo_size": n},
        model_params={"embedding_dim": d, "sqrt_embedding_dim": d ** 0.5, "encoder_layer_num": layers,
                      "qkv_dim": d // heads, "head_num": heads, "logit_clipping": 10, "ff_hidden_dim": ff},
        tester_params={"use_cuda": False, "cuda_device_num": 0, "model_load": {"path": work, "epoch": 0},
                       "test_data_load": {"filename": data, "index_begin": args.offset},
                       "test_episodes": args.num, "test_batch_size": args.num, "augmentation_enable": True,
                       "mode": "sgbs", "num_starting_points": args.beta, "sgbs_beta": args.beta,
                       "sgbs_gamma_minus1": args.gamma - 1})
    os.remove(link)
    tester.env.use_pkl_saved_problems(data, args.num, args.offset)
    os.remove(data)
    with torch.no_grad():
        score = tester._test_one_batch_simulation_guided_beam_search(0, args.num)
        env = tester.env
        reward = -env._get_travel_distance()  # the final beam's, [8 B, beta]
    out = {
        "source": "yd-kwon/SGBS CVRP/2_SGBS CVRPTester._test_one_batch_simulation_guided_beam_search",
        "data": os.path.basename(args.data), "offset": args.offset, "num": args.num,
        "beta": args.beta, "gamma": args.gamma, "torch": torch.__version__,
        "score": [float(x) for x in score],
        "beam_reward": [[float(x) for x in row] for row in reward],
        "beam_tours": env.selected_node_list.tolist(),
    }
    with open(args.out, "w") as f:
        json.dump(out, f)
    print("mean score", sum(out["score"]) / len(out["score"]))


if __name__ == "__main__":
    main()
