"""CORL's actor (the SAC-N / EDAC single files' ``Actor``: ``trunk`` = Linear, ReLU, ... ,
``mu`` and ``log_sigma`` heads, tanh-squashed) as the arrays of an edac actor file, so that a
PyTorch actor trained there is evaluated by ``edac eval``:

    policy = edac.Policy.from_arrays(edac.compat.corl.actor_arrays(actor.state_dict()),
                                     metadata={"env": "hopper-medium-v2", "max_action": "1"})
    policy.save("actor.safetensors")

PyTorch stores a Linear's weight as (out, in); an actor file as (in, out)."""
import re

import numpy as np


def _numpy(value):
    if hasattr(value, "detach"):  # a torch.Tensor, without importing torch
        value = value.detach().cpu().numpy()
    return np.ascontiguousarray(value, dtype=np.float32)


def actor_arrays(state_dict):
    """An edac actor's arrays from a CORL actor's state_dict (trunk.{0,2,4,...}, mu, log_sigma)."""
    out = {}
    trunk = sorted({int(m.group(1)) for k in state_dict if (m := re.fullmatch(r"trunk\.(\d+)\.weight", k))})
    if not trunk or "mu.weight" not in state_dict or "log_sigma.weight" not in state_dict:
        raise ValueError("actor_arrays: expected CORL's Actor keys trunk.<i>.weight/bias, mu.* and log_sigma.* "
                         f"(got {sorted(state_dict)})")
    for layer, index in enumerate(trunk):
        out[f"actor.hidden.{layer}.weight"] = _numpy(state_dict[f"trunk.{index}.weight"]).T.copy()
        out[f"actor.hidden.{layer}.bias"] = _numpy(state_dict[f"trunk.{index}.bias"])
    for ours, theirs in (("mean", "mu"), ("log_std", "log_sigma")):
        out[f"actor.{ours}.weight"] = _numpy(state_dict[f"{theirs}.weight"]).T.copy()
        out[f"actor.{ours}.bias"] = _numpy(state_dict[f"{theirs}.bias"])
    return out


def state_dict(arrays):
    """The inverse: an edac actor's arrays (Policy.to_arrays()) in CORL's names and PyTorch's layout."""
    out = {}
    layers = sorted(int(m.group(1)) for k in arrays if (m := re.fullmatch(r"actor\.hidden\.(\d+)\.weight", k)))
    for layer in layers:
        out[f"trunk.{2 * layer}.weight"] = np.ascontiguousarray(arrays[f"actor.hidden.{layer}.weight"].T)
        out[f"trunk.{2 * layer}.bias"] = arrays[f"actor.hidden.{layer}.bias"]
    for ours, theirs in (("mean", "mu"), ("log_std", "log_sigma")):
        out[f"{theirs}.weight"] = np.ascontiguousarray(arrays[f"actor.{ours}.weight"].T)
        out[f"{theirs}.bias"] = arrays[f"actor.{ours}.bias"]
    return out
