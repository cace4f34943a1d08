#!/usr/bin/env python3
"""EAS-Emb by the official EAS code (ahottung/EAS, source/eas_emb.py, its `run_eas_emb` unchanged), on CPU
with one thread, driving the current POMO architecture: the official EAS code was written for the first
POMO release, whose CVRP decoder differs; here a thin adapter hands its search the encoder and decoder
of yd-kwon/SGBS's POMO CVRPModel (the architecture nco's POMO reproduces), loaded with the weights of an
nco POMO model exported by `nco-import --to official`. The search itself (sampling, the imitation of
the per-instance incumbent, the loss, Adam on the pointer's node embeddings) is the official function.
Writes one CSV row per instance: its best cost over the 8 augmentations.

    EAS_DIR=/path/to/EAS SGBS_DIR=/path/to/SGBS run_official_eas_emb.py --checkpoint pomo_official.pt \
        --data cvrp50_uniform.pkl --heads 4 --num 100 --iterations 50 --batch 10 --seed 1 --out official_eas_emb.csv

Nothing of the official codes is copied here: their modules are imported from EAS_DIR and SGBS_DIR.
"""
import argparse
import os
import sys
import time
import types

import numpy as np
import torch

from official_pomo import load_exported_pomo, read_cvrp_records, write_costs


class PomoAdapter(torch.nn.Module):
    """What run_eas_emb calls on its actor, over the current POMO CVRP model."""

    def __init__(self, model):
        super().__init__()
        self.model = model
        self.node_prob_calculator = model.decoder  # run_eas_emb trains its single_head_key

    def reset(self, group_state):
        data = group_state.data  # (batch, N + 1, 3): x, y, demand / capacity; the depot first
        self.encoded_nodes = self.model.encoder(data[:, :1, :2], data[:, 1:, :])
        self.model.decoder.set_kv(self.encoded_nodes)

    def get_action_probabilities(self, group_state):
        index = group_state.current_node[:, :, None].expand(-1, -1, self.encoded_nodes.size(2))
        last = self.encoded_nodes.gather(dim=1, index=index)
        return self.model.decoder(last, group_state.loaded, ninf_mask=group_state.ninf_mask)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--checkpoint", required=True)
    ap.add_argument("--data", required=True)
    ap.add_argument("--num", type=int, default=100)
    ap.add_argument("--offset", type=int, default=0)
    ap.add_argument("--iterations", type=int, default=200)
    ap.add_argument("--batch", type=int, default=10)
    ap.add_argument("--lr", type=float, default=0.0041)
    ap.add_argument("--lam", type=float, default=0.013)
    ap.add_argument("--heads", type=int, default=8)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", required=True)
    args = ap.parse_args()
    eas, sgbs = os.environ.get("EAS_DIR"), os.environ.get("SGBS_DIR")
    if not eas or not sgbs:
        sys.exit("set EAS_DIR to a checkout of ahottung/EAS and SGBS_DIR to one of yd-kwon/SGBS")
    sys.path[:0] = [eas, os.path.join(sgbs, "CVRP", "2_SGBS")]
    torch.set_num_threads(1)
    torch.manual_seed(args.seed)
    from source.eas_emb import run_eas_emb  # noqa: E402  (the official search)
    from source.cvrp.utilities import get_episode_data, augment_and_repeat_episode_data  # noqa: E402
    from CVRPModel import CVRPModel  # noqa: E402  (the POMO CVRP architecture)

    state, model_params = load_exported_pomo(args.checkpoint, args.heads)
    model = CVRPModel(**model_params)
    model.load_state_dict(state)
    model.eval()

    records = read_cvrp_records(args.data)[args.offset:args.offset + args.num]
    coords = np.stack([np.array([r[0]] + list(r[1])) for r in records])
    demands = np.stack([np.array(r[2], dtype=float) / float(r[3]) for r in records])
    n = demands.shape[1]
    config = types.SimpleNamespace(batch_size=args.batch, p_runs=1, problem="CVRP", round_distances=False,
                                   max_iter=args.iterations, max_runtime=1e9, param_lr=args.lr, param_lambda=args.lam)
    start = time.time()
    costs, _ = run_eas_emb(PomoAdapter(model), (coords, demands), n, config, get_episode_data,
                           augment_and_repeat_episode_data)
    seconds = time.time() - start
    write_costs(args.out, args.offset, costs.tolist())
    print(f"official EAS-Emb: {args.num} instances, {args.iterations} iterations, mean {float(np.mean(costs)):.6f}, "
          f"{seconds:.1f} s ({seconds / args.num:.3f} s per instance)")


if __name__ == "__main__":
    main()
