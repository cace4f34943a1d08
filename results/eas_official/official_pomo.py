"""What both official-EAS drivers share: the weights of an nco POMO exported with `nco-import --to
official`, under the original POMO code's names, with the dimensions they imply; and the instances of
an MVMoE-format CVRP .pkl in the original POMO format; and the per-instance CSV both write."""
import pickle

import torch

# MVMoE's names (what nco exports) for two encoder sub-blocks of the original POMO code.
RENAMES = {"addAndNormalization1": "add_n_normalization_1", "addAndNormalization2": "add_n_normalization_2",
           "feedForward": "feed_forward"}


def load_exported_pomo(path, heads):
    """(state dict under the POMO names, model_params for the official POMO CVRP model)."""
    state = {}
    for key, value in torch.load(path, map_location="cpu")["model_state_dict"].items():
        for old, new in RENAMES.items():
            key = key.replace("." + old + ".", "." + new + ".")
        state[key] = value
    d = state["encoder.embedding_depot.weight"].size(0)
    layers = 1 + max(int(k.split(".")[2]) for k in state if k.startswith("encoder.layers."))
    ff = state["encoder.layers.0.feed_forward.W1.weight"].size(0)
    params = {"embedding_dim": d, "sqrt_embedding_dim": d ** 0.5, "encoder_layer_num": layers, "qkv_dim": d // heads,
              "head_num": heads, "logit_clipping": 10, "ff_hidden_dim": ff, "eval_type": "argmax"}
    return state, params


def read_cvrp_records(path):
    """(depot [x, y], customers, demands, capacity) per instance: MVMoE's files hold the depot as [[x, y]]."""
    with open(path, "rb") as f:
        records = pickle.load(f)
    return [(r[0][0] if isinstance(r[0][0], (list, tuple)) else r[0], r[1], r[2], r[3]) for r in records]


def write_costs(path, offset, costs):
    with open(path, "w") as f:
        f.write("index,obj\n")
        for i, v in enumerate(costs):
            f.write(f"{offset + i},{v!r}\n")
