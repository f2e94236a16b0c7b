#!/usr/bin/python3
"""core/control's networks and losses written again in PyTorch 1.13, for
torch_reference_test.cpp: the C++ test writes weights and inputs, this script computes the
losses and the gradient of every parameter, in double.

Usage: /usr/bin/python3 torch_reference.py DIR [DIR ...]   (one case per folder)
  reads  DIR/config.txt   "key value..." lines: observations, actions, features, real, fake,
                          rows, hidden (list), activation (relu|elu|tanh), clip, value_clip,
                          value_coefficient, entropy_coefficient, gradient_penalty
         DIR/{policy,value,disc}.manifest  ParamLayout::manifest(): "name offset rows cols"
         DIR/{policy,value,disc}.f64       the flat parameter buffers (little-endian float64)
         DIR/obs.f64 (rows x O), actions.f64 (rows x A), weights.f64 (rows), old_log_prob.f64,
         advantages.f64 (raw: normalized here per minibatch), old_values.f64, returns.f64
         (rows each), real.f64 (real x F), fake.f64 (fake x F)
  writes DIR/logp_grads.f64   d(sum_i w_i log pi(a_i|s_i))/d policy parameters
         DIR/ppo_grads.f64    d(L_pi - c_H H)/d policy parameters (clipped surrogate)
         DIR/value_grads.f64  d(c_V L_V)/d value parameters (clipped value loss)
         DIR/disc_grads.f64   d L_D/d discriminator parameters, the gradient penalty's
                              second-order term through torch.autograd.grad(create_graph=True)
         DIR/scalars.f64      [sum w logp, L_pi, H, L_V, L_D, least squares, penalty]
Every state_dict is loaded with strict=True from the manifests.
"""

import importlib.util
import sys
from pathlib import Path

import numpy as np
import torch
from torch import nn
from torch.distributions import Normal

# The manifest reader and the strict state_dict loader of the diffusion reference.
_spec = importlib.util.spec_from_file_location(
    "diffusion_torch_reference", Path(__file__).resolve().parent.parent / "diffusion" /
    "torch_reference.py")
_diffusion = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_diffusion)
read_manifest, load_flat = _diffusion.read_manifest, _diffusion.load_flat

ACTIVATIONS = {"relu": nn.ReLU, "elu": nn.ELU, "tanh": nn.Tanh}
PARSERS = {
    "activation": lambda v: v[0],
    "hidden": lambda v: [int(x) for x in v],
    **{k: lambda v: int(v[0]) for k in ("observations", "actions", "features", "real", "fake",
                                        "rows")},
    **{k: lambda v: float(v[0]) for k in ("clip", "value_clip", "value_coefficient",
                                          "entropy_coefficient", "gradient_penalty")},
}


def mlp(sizes, activation):
    """nn.Sequential(Linear, act, Linear, act, ..., Linear): names 0.weight, 2.weight, ..."""
    layers = []
    for i in range(len(sizes) - 1):
        layers.append(nn.Linear(sizes[i], sizes[i + 1]))
        if i + 2 < len(sizes):
            layers.append(ACTIVATIONS[activation]())
    return nn.Sequential(*layers)


class Policy(nn.Module):
    def __init__(self, c):
        super().__init__()
        self.mu = mlp([c["observations"], *c["hidden"], c["actions"]], c["activation"])
        self.log_std = nn.Parameter(torch.zeros(1, c["actions"]))

    def distribution(self, obs):
        return Normal(self.mu(obs), torch.exp(self.log_std).expand(obs.shape[0], -1))


class Value(nn.Module):
    def __init__(self, c):
        super().__init__()
        self.value = mlp([c["observations"], *c["hidden"], 1], c["activation"])

    def forward(self, obs):
        return self.value(obs).squeeze(-1)


class Disc(nn.Module):
    def __init__(self, c):
        super().__init__()
        self.disc = mlp([c["features"], *c["hidden"], 1], c["activation"])

    def forward(self, x):
        return self.disc(x).squeeze(-1)


def read_config(path):
    """config.txt as a dict, each value parsed by its key's PARSERS entry."""
    with open(path) as f:
        rows = [line.split() for line in f if line.strip()]
    unknown = [row[0] for row in rows if row[0] not in PARSERS]
    if unknown:
        sys.exit(f"torch_reference: unknown config keys {unknown}")
    return {row[0]: PARSERS[row[0]](row[1:]) for row in rows}


def write_grads(model, entries, size, path):
    grads = torch.zeros(size, dtype=torch.float64)
    named = dict(model.named_parameters())
    for name, offset, rows, cols in entries:
        grads[offset:offset + rows * cols] = named[name].grad.reshape(-1)
    grads.numpy().tofile(path)
    model.zero_grad(set_to_none=True)


def run_case(folder):
    c = read_config(f"{folder}/config.txt")

    def load(name, cols=None):
        data = torch.from_numpy(np.fromfile(f"{folder}/{name}", dtype="<f8"))
        return data if cols is None else data.reshape(-1, cols)

    nets = {}
    for key, cls in (("policy", Policy), ("value", Value), ("disc", Disc)):
        model = cls(c).to(torch.float64)
        entries = read_manifest(f"{folder}/{key}.manifest")
        flat = load(f"{key}.f64")
        load_flat(model, entries, flat)
        nets[key] = (model, entries, flat.numel())
    policy, value, disc = nets["policy"][0], nets["value"][0], nets["disc"][0]
    obs = load("obs.f64", c["observations"])
    actions = load("actions.f64", c["actions"])

    # sum_i w_i log pi(a_i | s_i)
    logp_sum = (policy.distribution(obs).log_prob(actions).sum(-1) * load("weights.f64")).sum()
    logp_sum.backward()
    write_grads(policy, *nets["policy"][1:], f"{folder}/logp_grads.f64")

    # PPO's clipped surrogate with the advantages normalized over the minibatch.
    dist = policy.distribution(obs)
    ratio = torch.exp(dist.log_prob(actions).sum(-1) - load("old_log_prob.f64"))
    adv = load("advantages.f64")
    adv = (adv - adv.mean()) / (adv.std() + 1e-8)
    surr1 = ratio * adv
    surr2 = torch.clamp(ratio, 1.0 - c["clip"], 1.0 + c["clip"]) * adv
    policy_loss = -torch.min(surr1, surr2).mean()
    entropy = dist.entropy().sum(-1).mean()
    (policy_loss - c["entropy_coefficient"] * entropy).backward()
    write_grads(policy, *nets["policy"][1:], f"{folder}/ppo_grads.f64")

    # The clipped value loss.
    v = value(obs)
    old_v, returns = load("old_values.f64"), load("returns.f64")
    v_clipped = old_v + torch.clamp(v - old_v, -c["value_clip"], c["value_clip"])
    value_loss = 0.5 * torch.max((v - returns) ** 2, (v_clipped - returns) ** 2).mean()
    (c["value_coefficient"] * value_loss).backward()
    write_grads(value, *nets["value"][1:], f"{folder}/value_grads.f64")

    # AMP's least-squares discriminator loss with the gradient penalty (double backward).
    real = load("real.f64", c["features"]).clone().requires_grad_(True)
    fake = load("fake.f64", c["features"])
    d_real, d_fake = disc(real), disc(fake)
    least_squares = ((d_real - 1) ** 2).mean() + ((d_fake + 1) ** 2).mean()
    (g,) = torch.autograd.grad(d_real.sum(), real, create_graph=True)
    penalty = 0.5 * c["gradient_penalty"] * g.square().sum(-1).mean()
    disc_loss = least_squares + penalty
    disc_loss.backward()
    write_grads(disc, *nets["disc"][1:], f"{folder}/disc_grads.f64")

    scalars = [logp_sum, policy_loss, entropy, value_loss, disc_loss, least_squares, penalty]
    np.array([float(s) for s in scalars], dtype="<f8").tofile(f"{folder}/scalars.f64")
    clipped = float(((ratio - 1).abs() > c["clip"]).double().mean())
    print(f"torch_reference: torch {torch.__version__}, {c['activation']}, hidden {c['hidden']}, "
          f"{c['rows']} rows, clipped ratios {clipped:.2f}")


if __name__ == "__main__":
    torch.set_num_threads(1)  # the cases are tiny; threads would only add noise
    for case_folder in sys.argv[1:]:
        run_case(case_folder)
