#!/usr/bin/python3
"""The same SAC-N / EDAC or CQL update as `edac bench update`, in PyTorch, for a side-by-side timing.

Written for this comparison (not copied from any project): ensemble critics as batched
matmuls over [N, in, out] weights, a tanh-Gaussian actor with separate heads, the official
update order (all losses from the start-of-step parameters, then alpha -> actor -> critics ->
Polyak), and the EDAC term through autograd's double backward (create_graph=True) on the
dataset actions. To give PyTorch its best case, the TD loss and the diversity term share one
critic forward (the official code runs two).

CQL (--algorithm cql) is CORL's MuJoCo CQL: two critics (batched, PyTorch's best case), 10
sampled actions per state from each of uniform, pi(s) and pi(s'), importance-sampled logsumexp
at temperature 1, weight 10, no Lagrange multiplier, learning rates 3e-4 (critics) and 3e-5
(actor, alpha), steps alpha -> actor -> critics -> Polyak.

Needs Debian's python3-torch (optional; never used by the tests or CI).
Usage: torch_update.py [--algorithm edac|cql] --num-critics 10 --eta 1 --batch 256 [--hidden 256,256,256]
                       [--obs-dim 17 --act-dim 6] [--threads 2] [--seconds 10] [--json]
"""
import argparse
import json
import math
import time

import torch
from torch import nn


class EnsembleLinear(nn.Module):
    def __init__(self, n, fan_in, fan_out, bound, bias_value=None):
        super().__init__()
        self.weight = nn.Parameter(torch.empty(n, fan_in, fan_out).uniform_(-bound, bound))
        b = torch.empty(n, 1, fan_out)
        b.fill_(bias_value) if bias_value is not None else b.uniform_(-bound, bound)
        self.bias = nn.Parameter(b)

    def forward(self, x):  # x: [N, B, in]
        return torch.baddbmm(self.bias, x, self.weight)


class Critics(nn.Module):
    def __init__(self, n, obs_dim, act_dim, hidden):
        super().__init__()
        sizes = [obs_dim + act_dim] + hidden
        self.hidden = nn.ModuleList(
            EnsembleLinear(n, i, o, 1 / math.sqrt(i), 0.1) for i, o in zip(sizes[:-1], sizes[1:]))
        self.out = EnsembleLinear(n, sizes[-1], 1, 3e-3)
        self.n = n

    def forward(self, obs, act):  # -> [N, B]
        x = torch.cat([obs, act], dim=-1)
        x = x.unsqueeze(0).expand(self.n, -1, -1) if x.dim() == 2 else x
        for layer in self.hidden:
            x = torch.relu(layer(x))
        return self.out(x).squeeze(-1)


class Actor(nn.Module):
    def __init__(self, obs_dim, act_dim, hidden):
        super().__init__()
        sizes = [obs_dim] + hidden
        self.trunk = nn.ModuleList(nn.Linear(i, o) for i, o in zip(sizes[:-1], sizes[1:]))
        for layer in self.trunk:
            nn.init.uniform_(layer.weight, -1 / math.sqrt(layer.out_features), 1 / math.sqrt(layer.out_features))
            nn.init.constant_(layer.bias, 0.1)
        self.mu = nn.Linear(sizes[-1], act_dim)
        self.log_std = nn.Linear(sizes[-1], act_dim)
        for head in (self.mu, self.log_std):
            nn.init.uniform_(head.weight, -1e-3, 1e-3)
            nn.init.uniform_(head.bias, -1e-3, 1e-3)

    def forward(self, obs):
        h = obs
        for layer in self.trunk:
            h = torch.relu(layer(h))
        mu = self.mu(h)
        std = torch.exp(torch.clamp(self.log_std(h), -5, 2))
        u = mu + std * torch.randn_like(mu)
        t = torch.tanh(u)
        log_prob = torch.distributions.Normal(mu, std).log_prob(u).sum(-1)
        log_prob = log_prob - torch.log(1 - t.pow(2) + 1e-6).sum(-1)
        return t, log_prob


def critics_and_targets(n, a, hidden):
    """n critics and their frozen target copy."""
    critics, targets = Critics(n, a.obs_dim, a.act_dim, hidden), Critics(n, a.obs_dim, a.act_dim, hidden)
    targets.load_state_dict(critics.state_dict())
    for q in targets.parameters():
        q.requires_grad_(False)
    return critics, targets


def polyak(targets, critics, tau):
    with torch.no_grad():
        for t, c in zip(targets.parameters(), critics.parameters()):
            t.mul_(1 - tau).add_(c, alpha=tau)


def random_data(a):
    """A random dataset to sample batches from, as `edac bench update` makes one."""
    rows = max(4 * a.batch, 50000)
    return rows, {"obs": torch.rand(rows, a.obs_dim) * 2 - 1, "act": torch.rand(rows, a.act_dim) * 2 - 1,
                  "rew": torch.rand(rows) * 2 - 1, "next": torch.rand(rows, a.obs_dim) * 2 - 1,
                  "done": (torch.arange(rows) % 100 == 0).float()}


def cql_update_function(a, hidden):
    """One CQL update of CORL's MuJoCo settings, on random data of the bench's shapes."""
    B, A, n = a.batch, a.act_dim, 10
    actor = Actor(a.obs_dim, A, hidden)
    critics, targets = critics_and_targets(2, a, hidden)
    log_alpha = torch.zeros((), requires_grad=True)
    actor_opt = torch.optim.Adam(actor.parameters(), lr=3e-5)
    critic_opt = torch.optim.Adam(critics.parameters(), lr=3e-4)
    alpha_opt = torch.optim.Adam([log_alpha], lr=3e-5)
    gamma, tau, target_entropy, weight, temp = 0.99, 5e-3, -float(A), 10.0, 1.0
    rows, data = random_data(a)
    uniform_log_density = A * math.log(0.5)

    def update():
        idx = torch.randint(0, rows, (B,))
        s, act, r, s2, d = (data[k][idx] for k in ("obs", "act", "rew", "next", "done"))
        pi, log_pi = actor(s)
        alpha_loss = -(log_alpha * (log_pi + target_entropy).detach()).mean()
        alpha = log_alpha.exp().detach()
        actor_loss = (alpha * log_pi - critics(s, pi).min(0).values).mean()
        q_data = critics(s, act)  # [2, B]
        with torch.no_grad():
            a2, _ = actor(s2)
            y = r + gamma * (1 - d) * targets(s2, a2).min(0).values
        td_loss = ((q_data - y) ** 2).mean(1).sum()
        # The penalty: n actions per state from each proposal, through both critics in one pass.
        s_rep = s.repeat_interleave(n, 0)
        with torch.no_grad():
            a_cur, lp_cur = actor(s_rep)
            a_next, lp_next = actor(s2.repeat_interleave(n, 0))
        a_rand = torch.rand(B * n, A) * 2 - 1
        q_samples = critics(torch.cat([s_rep] * 3), torch.cat([a_rand, a_cur, a_next]))  # [2, 3Bn]
        q_rand, q_cur, q_next = (q.reshape(2, B, n) for q in q_samples.split(B * n, dim=1))
        cat = torch.cat([q_rand - uniform_log_density, q_next - lp_next.reshape(1, B, n),
                         q_cur - lp_cur.reshape(1, B, n)], dim=-1)
        penalty = (temp * torch.logsumexp(cat / temp, dim=-1) - q_data).mean(1).sum()
        critic_loss = td_loss + weight * penalty
        alpha_opt.zero_grad()
        alpha_loss.backward()
        alpha_opt.step()
        actor_opt.zero_grad()
        actor_loss.backward()
        actor_opt.step()
        critic_opt.zero_grad()
        critic_loss.backward()
        critic_opt.step()
        polyak(targets, critics, tau)

    return update


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--algorithm", default="", help="edac or sac-n (by --eta) or cql")
    p.add_argument("--num-critics", type=int, default=10)
    p.add_argument("--eta", type=float, default=1.0)
    p.add_argument("--batch", type=int, default=256)
    p.add_argument("--hidden", default="256,256,256")
    p.add_argument("--obs-dim", type=int, default=17)
    p.add_argument("--act-dim", type=int, default=6)
    p.add_argument("--threads", type=int, default=2)
    p.add_argument("--seconds", type=float, default=10.0)
    p.add_argument("--json", action="store_true")
    a = p.parse_args()
    torch.set_num_threads(a.threads)
    torch.manual_seed(0)
    hidden = [int(h) for h in a.hidden.split(",")]
    N, B, A = a.num_critics, a.batch, a.act_dim
    if a.algorithm == "cql":
        run(a, cql_update_function(a, hidden))
        return
    if a.algorithm not in ("", "edac", "sac-n"):
        raise SystemExit(f"torch_update.py: no PyTorch update for '{a.algorithm}' (edac, sac-n, cql)")

    actor = Actor(a.obs_dim, A, hidden)
    critics, targets = critics_and_targets(N, a, hidden)
    log_alpha = torch.zeros((), requires_grad=True)
    actor_opt = torch.optim.Adam(actor.parameters(), lr=3e-4)
    critic_opt = torch.optim.Adam(critics.parameters(), lr=3e-4)
    alpha_opt = torch.optim.Adam([log_alpha], lr=3e-4)
    gamma, tau, target_entropy = 0.99, 5e-3, -float(A)

    rows, data = random_data(a)

    def update():
        idx = torch.randint(0, rows, (B,))
        s, act, r, s2, d = (data[k][idx] for k in ("obs", "act", "rew", "next", "done"))
        alpha = log_alpha.exp().detach()
        # All losses from the start-of-step parameters.
        pi, log_pi = actor(s)
        alpha_loss = -(log_alpha * (log_pi.detach() + target_entropy)).mean()
        actor_loss = (alpha * log_pi - critics(s, pi).min(0).values).mean()
        with torch.no_grad():
            a2, log_pi2 = actor(s2)
            y = r + gamma * (1 - d) * (targets(s2, a2).min(0).values - alpha * log_pi2)
        act_n = act.unsqueeze(0).expand(N, -1, -1).clone().requires_grad_(a.eta > 0)
        q = critics(s.unsqueeze(0).expand(N, -1, -1), act_n)
        critic_loss = ((q - y) ** 2).mean(1).sum()
        if a.eta > 0:
            g, = torch.autograd.grad(q.sum(), act_n, create_graph=True)
            g = g / (g.norm(dim=-1, keepdim=True) + 1e-10)
            g = g.transpose(0, 1)  # [B, N, A]
            cos = torch.bmm(g, g.transpose(1, 2))
            mask = 1 - torch.eye(N).unsqueeze(0)
            critic_loss = critic_loss + a.eta * ((cos * mask).sum((1, 2)) / (N - 1)).mean()
        alpha_opt.zero_grad()
        alpha_loss.backward()
        alpha_opt.step()
        actor_opt.zero_grad()
        actor_loss.backward()
        actor_opt.step()
        critic_opt.zero_grad()  # also drops what the actor loss put into the critics
        critic_loss.backward()
        critic_opt.step()
        polyak(targets, critics, tau)

    run(a, update)


def run(a, update):
    for _ in range(3):
        update()
    start, n = time.perf_counter(), 0
    while True:
        update()
        n += 1
        elapsed = time.perf_counter() - start
        if elapsed >= a.seconds and n >= 3:
            break
    result = {"updates_per_s": n / elapsed, "updates": n, "seconds": elapsed, "threads": a.threads,
              "torch": torch.__version__}
    if a.json:
        print(json.dumps(result))
    else:
        print(f"PyTorch {torch.__version__}: {n / elapsed:.2f} updates/s ({n} updates in {elapsed:.1f} s, "
              f"{a.threads} threads)")


if __name__ == "__main__":
    main()
