#!/usr/bin/env python3
"""Time the official MVMoE code on nco-bench's training workload (or, with --mode eval, the
evaluation workload of the performance targets), for same-hour comparisons.

Not part of nco: it imports an unmodified checkout of the official repository (fetch
RoyalSkye/Routing-MVMoE, commit af29e5a) and drives its public pieces -- the CVRP env, the
model classes and torch's Adam -- through the REINFORCE step of its Trainer: a POMO rollout
with multinomial sampling, the shared-baseline loss, backward, optimizer step. Batches are
fresh `get_random_problems` draws whose generation is outside the timer, as in nco-bench.

Run it at the official code's best (docs/PERFORMANCE.md): one torch thread, tcmalloc preloaded:

    LD_PRELOAD=/usr/lib/x86_64-linux-gnu/libtcmalloc.so.4 \
        python3 scripts/bench_official.py --repo PATH --model mtpomo --n 50 --threads 1

Prints one JSON line: seconds per step of every timed step, their mean and median, and the
decoding steps of each rollout (the time per step depends on them).

--mode eval times the official Tester's `_test_one_batch` loop (x8 augmentation, argmax, autograd
on during decoding as in the official Tester, only pre_forward under no_grad) on the first
--instances instances of --data in batches of --batch (10 at the official code's best), with the
2-layer MTPOMO of golden/mtpomo (--weights weights.pt, a plain state dict):

    LD_PRELOAD=... python3 scripts/bench_official.py --repo PATH --mode eval --weights W --data cvrp50_uniform.pkl
"""
import argparse
import json
import statistics
import sys
import time


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--repo", required=True, help="checkout of RoyalSkye/Routing-MVMoE")
    parser.add_argument("--model", choices=["mtpomo", "mvmoe4e"], default="mtpomo")
    parser.add_argument("--n", type=int, default=50, help="customers (= POMO starts)")
    parser.add_argument("--batch", type=int, default=64)
    parser.add_argument("--warmup", type=int, default=1)
    parser.add_argument("--timed", type=int, default=5)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--seed", type=int, default=1234)
    parser.add_argument("--mode", choices=["train", "eval"], default="train")
    parser.add_argument("--weights", help="eval: state dict of a 2-layer MTPOMO (golden/mtpomo/weights.pt)")
    parser.add_argument("--data", help="eval: MVMoE-format .pkl instance file")
    parser.add_argument("--instances", type=int, default=40, help="eval: first instances of --data")
    parser.add_argument("--repeats", type=int, default=3, help="eval: timed passes (all printed)")
    args = parser.parse_args()
    if args.mode == "eval":
        evaluate(args)
        return

    sys.path.insert(0, args.repo)
    import torch
    from envs.CVRPEnv import CVRPEnv
    from models.MTLModel import MTLModel
    from models.MOEModel import MOEModel
    import random
    import numpy

    torch.set_num_threads(args.threads)
    cpu = torch.device("cpu")
    params = dict(embedding_dim=128, sqrt_embedding_dim=128 ** 0.5, encoder_layer_num=6,
                  decoder_layer_num=1, qkv_dim=16, head_num=8, logit_clipping=10,
                  ff_hidden_dim=512, eval_type="softmax", norm="instance", norm_loc="norm_last",
                  problem="Train_ALL", device=cpu)
    if args.model == "mvmoe4e":
        params.update(num_experts=4, topk=2, expert_loc=["Enc0", "Enc1", "Enc2", "Enc3", "Enc4", "Enc5", "Dec"],
                      routing_level="node", routing_method="input_choice")
    # The official utils.seed_everything, without importing utils (it needs tqdm, scipy, matplotlib).
    random.seed(args.seed)
    numpy.random.seed(args.seed)
    torch.manual_seed(args.seed)
    model = (MOEModel if args.model == "mvmoe4e" else MTLModel)(**params)
    optimizer = torch.optim.Adam(model.parameters(), lr=1e-4, weight_decay=1e-6)
    env = CVRPEnv(problem_size=args.n, pomo_size=args.n, device=cpu)

    seconds, decode_steps = [], []
    for step in range(args.warmup + args.timed):
        data = env.get_random_problems(args.batch, args.n)
        begin = time.perf_counter()
        model.train()
        model.set_eval_type("softmax")
        env.load_problems(args.batch, problems=data, aug_factor=1)
        reset_state, _, _ = env.reset()
        model.pre_forward(reset_state)
        probs = []
        state, reward, done = env.pre_step()
        rollout_steps = 0
        while not done:
            selected, prob = model(state)
            state, reward, done = env.step(selected)
            probs.append(prob)
            rollout_steps += 1
        advantage = reward - reward.float().mean(dim=1, keepdim=True)
        loss = (-advantage * torch.stack(probs, dim=2).log().sum(dim=2)).mean()
        if hasattr(model, "aux_loss"):
            loss = loss + model.aux_loss
        model.zero_grad()
        loss.backward()
        optimizer.step()
        if step >= args.warmup:
            seconds.append(time.perf_counter() - begin)
            decode_steps.append(rollout_steps)

    print(json.dumps({"workload": f"official train {args.model} N={args.n} batch={args.batch}",
                      "threads": args.threads, "s_per_step": seconds,
                      "mean_s_per_step": statistics.mean(seconds),
                      "median_s_per_step": statistics.median(seconds),
                      "decode_steps": decode_steps}))


def evaluate(args):
    sys.path.insert(0, args.repo)
    import torch
    from envs.CVRPEnv import CVRPEnv
    from models.MTLModel import MTLModel

    if args.weights is None or args.data is None:
        sys.exit("bench_official.py --mode eval needs --weights and --data")
    torch.set_num_threads(args.threads)
    cpu = torch.device("cpu")
    model = MTLModel(embedding_dim=128, sqrt_embedding_dim=128 ** 0.5, encoder_layer_num=2, decoder_layer_num=1,
                     qkv_dim=16, head_num=8, logit_clipping=10, ff_hidden_dim=512, eval_type="argmax",
                     norm="instance", norm_loc="norm_last", problem="Train_ALL", device=cpu)
    model.load_state_dict(torch.load(args.weights, map_location=cpu))
    model.eval()
    model.set_eval_type("argmax")
    env = CVRPEnv(problem_size=args.n, pomo_size=args.n, device=cpu)
    data = env.load_dataset(args.data, offset=0, num_samples=args.instances)
    passes, scores, decode_steps = [], [], []
    for _ in range(args.repeats):
        begin = time.perf_counter()
        total, steps = 0.0, []
        for first in range(0, args.instances, args.batch):
            batch = tuple(t[first:first + args.batch] for t in data)
            size = batch[0].size(0)
            env.load_problems(size, problems=batch, aug_factor=8)
            reset_state, _, _ = env.reset()
            with torch.no_grad():
                model.pre_forward(reset_state)
            state, reward, done = env.pre_step()
            rollout_steps = 0
            while not done:
                selected, _ = model(state)
                state, reward, done = env.step(selected)
                rollout_steps += 1
            best = reward.reshape(8, size, env.pomo_size).max(dim=2)[0].max(dim=0)[0]
            total += float(-best.sum())
            steps.append(rollout_steps)
        passes.append(time.perf_counter() - begin)
        scores.append(total / args.instances)
        decode_steps = steps
    print(json.dumps({"workload": f"official eval mtpomo-2L N={args.n} instances={args.instances} aug=8 batch={args.batch}",
                      "threads": args.threads, "seconds": passes, "best_seconds": min(passes),
                      "mean_aug_score": scores[0], "decode_steps": decode_steps}))


if __name__ == "__main__":
    main()
