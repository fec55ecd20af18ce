"""A PPO minibatch step (rl-zoo3's 64 samples, 64x64 policy and value nets, fused Adam) eager
against torch.compile'd, on synthetic data, one thread: first the policy's evaluate_actions
compiled alone, then the whole loss.

    .venv/bin/python experiments/ppo-speed/compiled_loss.py
"""
import time, torch, numpy as np, gymnasium as gym
from stable_baselines3.common.policies import ActorCriticPolicy
torch.set_num_threads(1)
obs_space = gym.spaces.Box(-np.inf, np.inf, (53,), np.float32)
act_space = gym.spaces.Box(-1, 1, (20,), np.float32)
def make():
    torch.manual_seed(0)
    return ActorCriticPolicy(obs_space, act_space, lambda _: 2.5e-4, net_arch={"pi": [64, 64], "vf": [64, 64]},
                             optimizer_kwargs={"eps": 1e-5, "fused": True})
g = torch.Generator().manual_seed(1)
O = torch.randn(64, 53, generator=g); A = torch.rand(64, 20, generator=g) * 2 - 1
ADV = torch.randn(64, generator=g); OLDLP = torch.randn(64, generator=g) - 20; RET = torch.randn(64, generator=g)
def step(policy, evaluate):
    values, log_prob, entropy = evaluate(O, A)
    values = values.flatten()
    adv = (ADV - ADV.mean()) / (ADV.std() + 1e-8)
    ratio = torch.exp(log_prob - OLDLP)
    l1 = adv * ratio; l2 = adv * torch.clamp(ratio, 0.8, 1.2)
    pg = -torch.min(l1, l2).mean()
    vl = torch.nn.functional.mse_loss(RET, values)
    el = -torch.mean(-log_prob) if entropy is None else -torch.mean(entropy)
    loss = pg + 0.0 * el + 0.5 * vl
    with torch.no_grad():
        lr = log_prob - OLDLP
        kl = torch.mean((torch.exp(lr) - 1) - lr).cpu().numpy()
    policy.optimizer.zero_grad()
    loss.backward()
    torch.nn.utils.clip_grad_norm_(policy.parameters(), 0.5)
    policy.optimizer.step()
def bench(policy, evaluate, n=1500):
    for _ in range(50): step(policy, evaluate)
    t = time.perf_counter()
    for _ in range(n): step(policy, evaluate)
    return (time.perf_counter() - t) / n * 1e3
p = make(); e = bench(p, p.evaluate_actions)
q = make(); t0 = time.perf_counter(); ce = torch.compile(q.evaluate_actions)
step(q, ce); print("compile s", time.perf_counter() - t0)
c = bench(q, ce)
print(f"eager {e:.3f} ms, compiled evaluate_actions {c:.3f} ms, ratio {e/c:.2f}")

def loss_fn(policy, O, A, ADV, OLDLP, RET):
    values, log_prob, entropy = policy.evaluate_actions(O, A)
    values = values.flatten()
    adv = (ADV - ADV.mean()) / (ADV.std() + 1e-8)
    ratio = torch.exp(log_prob - OLDLP)
    l1 = adv * ratio; l2 = adv * torch.clamp(ratio, 0.8, 1.2)
    pg = -torch.min(l1, l2).mean()
    vl = torch.nn.functional.mse_loss(RET, values)
    el = -torch.mean(entropy)
    lr = (log_prob - OLDLP).detach()
    return pg + 0.0 * el + 0.5 * vl, torch.mean((torch.exp(lr) - 1) - lr)
def step2(policy, f):
    loss, kl = f(policy, O, A, ADV, OLDLP, RET)
    kl.numpy()
    policy.optimizer.zero_grad()
    loss.backward()
    torch.nn.utils.clip_grad_norm_(policy.parameters(), 0.5, foreach=True)
    policy.optimizer.step()
def bench2(policy, f, n=1500):
    for _ in range(50): step2(policy, f)
    t = time.perf_counter()
    for _ in range(n): step2(policy, f)
    return (time.perf_counter() - t) / n * 1e3
r = make(); e2 = bench2(r, loss_fn)
s_ = make(); cf = torch.compile(loss_fn); t0 = time.perf_counter(); step2(s_, cf); print("compile s", time.perf_counter() - t0)
c2 = bench2(s_, cf)
print(f"eager whole loss {e2:.3f} ms, compiled loss {c2:.3f} ms, ratio {e2/c2:.2f}")
