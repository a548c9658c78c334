"""PyTorch reference of the learner's network and CQL update (method.md §8).

Written independently of the Rust code from the same formulas, with PyTorch's own
building blocks (nn.Linear, nn.LayerNorm, scaled_dot_product_attention, torch.optim.AdamW,
clip_grad_norm_), so that agreement between the two is evidence, not tautology.

    python cql_reference.py update --state S --batch B --config C --out O
        one update from the weights in S (written by the Rust agent) on batch B
        with the noise in B; writes losses and the updated weights to O.
    python cql_reference.py bench --config C --batch-size N --updates K [--attention factored]
        prints updates per second of the same update on random data; `factored` computes the
        attention as the Rust encoder does (projections moved to the query side), for a
        like-for-like speed comparison. `update` always uses the textbook form.
"""
import argparse
import json
import sys
import time

import torch
import torch.nn as nn
import torch.nn.functional as F
from safetensors.torch import load_file, save_file

HALF = torch.tensor([6.0, 0.3])
OBS_KEYS = ["ego", "agents", "agents_mask", "map", "map_mask", "traffic_lights", "goal", "goal_mask"]


class Mlp(nn.Module):
    def __init__(self, inp, hidden, out, layer_norm):
        super().__init__()
        self.n, self.layer_norm = len(hidden), layer_norm
        width = inp
        for i, h in enumerate(hidden):
            setattr(self, f"fc{i}", nn.Linear(width, h))
            if layer_norm:
                setattr(self, f"ln{i}", nn.LayerNorm(h))
            width = h
        self.out = nn.Linear(width, out)

    def forward(self, x):
        for i in range(self.n):
            x = getattr(self, f"fc{i}")(x)
            if self.layer_norm:
                x = getattr(self, f"ln{i}")(x)
            x = torch.relu(x)
        return self.out(x)


class Attention(nn.Module):
    # "textbook" projects every token; "factored" folds W_k and W_v onto the single query.
    form = "textbook"

    def __init__(self, d, heads):
        super().__init__()
        self.q, self.k, self.v, self.out = (nn.Linear(d, d) for _ in range(4))
        self.heads = heads

    def forward(self, query, tokens, mask):
        if self.form == "factored":
            return self.forward_factored(query, tokens, mask)
        b, n, d = tokens.shape
        h, dh = self.heads, d // self.heads
        q = self.q(query).view(b, h, 1, dh)
        k = self.k(tokens).view(b, n, h, dh).transpose(1, 2)
        v = self.v(tokens).view(b, n, h, dh).transpose(1, 2)
        valid = mask > 0
        any_valid = valid.any(dim=1)
        # Rows with no valid key would be NaN; let them attend everywhere and zero them afterwards.
        attend = valid | ~any_valid[:, None]
        ctx = F.scaled_dot_product_attention(q, k, v, attn_mask=attend[:, None, None, :])
        return self.out(ctx.reshape(b, d)), any_valid

    def forward_factored(self, query, tokens, mask):
        b, n, d = tokens.shape
        h, dh = self.heads, d // self.heads
        q = self.q(query).view(b, h, dh)
        w_k, w_v = self.k.weight.view(h, dh, d), self.v.weight.view(h, dh, d)
        logits = torch.einsum("bhe,hed->bhd", q, w_k) @ tokens.transpose(1, 2)
        logits = (logits + (q * self.k.bias.view(1, h, dh)).sum(-1, keepdim=True)) / dh ** 0.5
        valid = mask > 0
        any_valid = valid.any(dim=1)
        attend = valid | ~any_valid[:, None]
        weights = torch.softmax(logits.masked_fill(~attend[:, None, :], float("-inf")), -1)
        ctx = torch.einsum("bhd,hed->bhe", weights @ tokens, w_v).reshape(b, d) + self.v.bias
        return self.out(ctx), any_valid


class Encoder(nn.Module):
    def __init__(self, d, heads, agent_dim=10, lane_dim=20):
        super().__init__()
        self.ego = nn.Linear(1, d)
        self.agent = nn.Linear(agent_dim, d)
        self.lane = nn.Linear(lane_dim, d)
        self.traffic_light = nn.Linear(2, d)
        self.goal = nn.Linear(2, d)
        self.attention = Attention(d, heads)
        self.norm = nn.LayerNorm(d)

    def forward(self, o):
        ego = torch.relu(self.ego(o["ego"]))
        agents = torch.relu(self.agent(o["agents"]))
        lanes = torch.relu(self.lane(o["map"]))
        tl = torch.relu(self.traffic_light(o["traffic_lights"]))
        goals = torch.relu(self.goal(o["goal"]))
        gm = o["goal_mask"].unsqueeze(-1)
        goal_summary = (goals * gm).sum(1) / gm.sum(1).clamp(min=1.0)
        tokens = torch.cat([agents, lanes], 1)
        mask = torch.cat([o["agents_mask"], o["map_mask"]], 1)
        att, any_valid = self.attention(ego + goal_summary, tokens, mask)
        att = self.norm(att) * any_valid[:, None].float()
        return torch.cat([ego, att, goal_summary, tl], 1)


class Actor(nn.Module):
    def __init__(self, net):
        super().__init__()
        d = net["embed_dim"]
        self.encoder = Encoder(d, net["heads"])
        self.head = Mlp(4 * d, net["hidden"], 2, True)

    def forward(self, o):
        return torch.tanh(self.head(self.encoder(o))) * HALF


class Critic(nn.Module):
    def __init__(self, net):
        super().__init__()
        d = net["embed_dim"]
        self.encoder = Encoder(d, net["heads"])
        self.q1 = Mlp(4 * d + 2, net["hidden"], 1, False)
        self.q2 = Mlp(4 * d + 2, net["hidden"], 1, False)

    def q(self, enc, a):
        x = torch.cat([enc, a / HALF], -1)
        return self.q1(x).squeeze(-1), self.q2(x).squeeze(-1)


def bc_lambda(cfg, step):
    if not cfg["bc"] or cfg["bc_ramp_steps"] == 0:
        return 1.0
    frac = min(step / cfg["bc_ramp_steps"], 1.0)
    return cfg["bc_lambda_start"] + (1.0 - cfg["bc_lambda_start"]) * frac


class Agent:
    def __init__(self, cfg):
        if cfg["net"]["share_encoder"]:
            sys.exit("the reference implements the default separate-encoder agent only")
        self.cfg = cfg
        self.actor, self.critic, self.target = Actor(cfg["net"]), Critic(cfg["net"]), Critic(cfg["net"])
        self.actor_opt = torch.optim.AdamW(self.actor.parameters(), lr=cfg["actor_lr"], weight_decay=cfg["weight_decay"])
        self.critic_opt = torch.optim.AdamW(self.critic.parameters(), lr=cfg["critic_lr"], weight_decay=cfg["weight_decay"])
        self.step = 0

    def load(self, state):
        for prefix, module in [("actor", self.actor), ("critic", self.critic), ("target", self.target)]:
            own = {k[len(prefix) + 1:]: v for k, v in state.items() if k.startswith(prefix + ".")}
            module.load_state_dict(own, strict=True)
        self.step = int(state["train.step"][0])

    def update(self, batch, uniform, gaussian):
        cfg = self.cfg
        o = {k: batch["obs." + k] for k in OBS_KEYS}
        o2 = {k: batch["next_obs." + k] for k in OBS_KEYS}
        action, reward, done = batch["action"], batch["reward"], batch["done"]
        lam = bc_lambda(cfg, self.step)

        enc = self.critic.encoder(o)
        policy = self.actor(o)
        with torch.no_grad():
            t1, t2 = self.target.q(self.target.encoder(o2), self.actor(o2))
            y = reward + cfg["gamma"] * (1.0 - done) * torch.min(t1, t2)
        q1, q2 = self.critic.q(enc, action)
        td = F.mse_loss(q1, y) + F.mse_loss(q2, y)
        centred = policy.detach().unsqueeze(1) + gaussian * HALF * cfg["policy_noise"]
        centred = torch.max(torch.min(centred, HALF), -HALF)
        sampled = torch.cat([uniform * HALF, centred], 1)
        s1, s2 = self.critic.q(enc.unsqueeze(1).expand(-1, sampled.shape[1], -1), sampled)
        cql = cfg["alpha"] * ((torch.logsumexp(s1, 1) - q1).mean() + (torch.logsumexp(s2, 1) - q2).mean())
        critic_loss = td + cql
        self.critic_opt.zero_grad()
        critic_loss.backward()
        torch.nn.utils.clip_grad_norm_(self.critic.parameters(), cfg["grad_clip_norm"])
        self.critic_opt.step()

        p1, p2 = self.critic.q(enc.detach(), policy)
        q_pi = torch.min(p1, p2).mean()
        bc_mse = F.mse_loss(policy / HALF, action / HALF)
        actor_loss = -lam * q_pi + (1.0 - lam) * bc_mse if cfg["bc"] else -q_pi
        self.actor_opt.zero_grad()
        actor_loss.backward()
        torch.nn.utils.clip_grad_norm_(self.actor.parameters(), cfg["grad_clip_norm"])
        self.actor_opt.step()

        with torch.no_grad():
            for t, s in zip(self.target.parameters(), self.critic.parameters()):
                t.mul_(1.0 - cfg["tau"]).add_(s * cfg["tau"])
        self.step += 1
        return {"critic_loss": critic_loss.item(), "td_loss": td.item(), "cql_loss": cql.item(),
                "actor_loss": actor_loss.item(), "q_policy": q_pi.item(), "bc_mse": bc_mse.item()}


def cmd_update(args):
    cfg = json.load(open(args.config))
    agent = Agent(cfg)
    agent.load(load_file(args.state))
    batch = load_file(args.batch)
    losses = agent.update(batch, batch["noise.uniform"], batch["noise.gaussian"])
    out = {f"loss.{k}": torch.tensor([v], dtype=torch.float64) for k, v in losses.items()}
    for prefix, module in [("actor", agent.actor), ("critic", agent.critic), ("target", agent.target)]:
        for name, p in module.state_dict().items():
            out[f"{prefix}.{name}"] = p.detach().contiguous()
    save_file(out, args.out)


def random_batch(b, n):
    def obs():
        m = lambda k: (torch.rand(b, k) > 0.3).float()
        return {"ego": torch.randn(b, 1), "agents": torch.randn(b, 16, 10), "agents_mask": m(16),
                "map": torch.randn(b, 64, 20), "map_mask": m(64), "traffic_lights": torch.randn(b, 2),
                "goal": torch.randn(b, 5, 2), "goal_mask": m(5)}
    batch = {**{"obs." + k: v for k, v in obs().items()}, **{"next_obs." + k: v for k, v in obs().items()}}
    batch.update(action=(torch.rand(b, 2) * 2 - 1) * HALF, reward=torch.randn(b), done=(torch.rand(b) > 0.9).float())
    return batch, torch.rand(b, n, 2) * 2 - 1, torch.randn(b, n, 2)


def cmd_bench(args):
    cfg = json.load(open(args.config))
    torch.manual_seed(0)
    agent = Agent(cfg)
    batch, uniform, gaussian = random_batch(args.batch_size, cfg["num_sampled_actions"])
    if args.attention == "factored":
        # Timing a different function would mean nothing: both forms must give the same encoding.
        o = {k: batch["obs." + k] for k in OBS_KEYS}
        with torch.no_grad():
            textbook = agent.critic.encoder(o)
            Attention.form = "factored"
            factored = agent.critic.encoder(o)
        gap = (textbook - factored).abs().max().item()
        if gap > 1e-4:
            sys.exit(f"factored attention differs from the textbook form by {gap}")
    for _ in range(args.warmup):
        agent.update(batch, uniform, gaussian)
    start, cpu_start = time.perf_counter(), time.process_time()
    for _ in range(args.updates):
        agent.update(batch, uniform, gaussian)
    elapsed, cpu = time.perf_counter() - start, time.process_time() - cpu_start
    print(json.dumps({"updates_per_s": args.updates / elapsed, "updates_per_cpu_s": args.updates / cpu,
                      "threads": torch.get_num_threads(), "torch": torch.__version__}))


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="cmd", required=True)
    u = sub.add_parser("update")
    for k in ("state", "batch", "config", "out"):
        u.add_argument(f"--{k}", required=True)
    b = sub.add_parser("bench")
    b.add_argument("--config", required=True)
    b.add_argument("--batch-size", type=int, default=512)
    b.add_argument("--updates", type=int, default=10)
    b.add_argument("--warmup", type=int, default=2)
    b.add_argument("--attention", choices=["textbook", "factored"], default="textbook")
    args = p.parse_args()
    {"update": cmd_update, "bench": cmd_bench}[args.cmd](args)


if __name__ == "__main__":
    main()
