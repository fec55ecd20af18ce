"""The arithmetic floor of SAC's update (:mod:`optimizers.sac.arithmetic`): the matrix products it
lists are products SB3's own ``SAC.train`` does, so the time they take alone is a floor under any
implementation of the update, and the bench's ceiling is computed from it as documented."""

from __future__ import annotations

from collections import Counter

import gymnasium as gym
import torch
from stable_baselines3 import SAC
from torch.utils._python_dispatch import TorchDispatchMode

import humanoid_crawl_env  # noqa: F401  (registers HumanoidCrawl-v0)
from optimizers.sac import arithmetic

_PRODUCTS = {torch.ops.aten.mm.default: (0, 1), torch.ops.aten.addmm.default: (1, 2)}


class _Products(TorchDispatchMode):
    """Records the shape of every matrix product torch runs, as ``(m, k, n)`` up to a transpose."""

    def __init__(self) -> None:
        super().__init__()
        self.seen: Counter[tuple[int, int, int]] = Counter()

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):
        if func in _PRODUCTS:
            a, b = (args[i] for i in _PRODUCTS[func])
            self.seen[_canonical((a.shape[0], a.shape[1], b.shape[1]))] += 1
        return func(*args, **(kwargs or {}))


def _canonical(product: tuple[int, int, int]) -> tuple[int, int, int]:
    m, k, n = product
    return (min(m, n), k, max(m, n))


def _sb3_products(net_arch: list[int], batch_size: int) -> tuple[Counter, int, int]:
    env = gym.make("HumanoidCrawl-v0", max_episode_steps=60)
    model = SAC("MlpPolicy", env, batch_size=batch_size, learning_starts=20, seed=1, device="cpu",
                policy_kwargs={"net_arch": net_arch})
    model.learn(30)  # fills the buffer past learning_starts
    recorder = _Products()
    with recorder:
        model.train(gradient_steps=1, batch_size=batch_size)
    shape = env.observation_space.shape[0], env.action_space.shape[0]
    env.close()
    return recorder.seen, *shape


def test_sb3s_update_does_the_floors_products_and_exactly_the_documented_extras():
    """SB3's one gradient step, recorded product by product, is the floor's products, the critics'
    weight gradients of the actor's loss added, and the critics' first-layer input gradients
    taken over the whole input instead of the action's columns: a product missing from the
    floor, or one it lists that SB3 does not do, fails here."""
    seen, observation_dim, action_dim = _sb3_products([24, 16], batch_size=8)
    floor = Counter(map(_canonical, arithmetic.gradient_step_products(observation_dim, action_dim, (24, 16),
                                                                      batch_size=8)))
    added, widened = arithmetic.sb3_extra_products(observation_dim, action_dim, (24, 16), batch_size=8)
    narrow = Counter(_canonical((8, 24, action_dim)) for _ in widened)
    assert narrow <= floor
    expected = floor - narrow + Counter(map(_canonical, added)) + Counter(map(_canonical, widened))
    assert seen == expected
    assert arithmetic.multiply_adds(list(floor.elements())) < sum(m * k * n * c for (m, k, n), c in seen.items())


def test_the_bench_notes_state_the_floor_and_its_ceiling_against_sb3s_rate():
    """floor_notes, given a step's products' time, prints it and the ceiling over the bench run's
    trained steps (16,800 at 60 Hz, 15,800 of them with an update), and that over SB3's steady rate."""
    from optimizers.sac import bench

    lines = bench.floor_notes({bench.SB3: (1.0, 2.0, 2.5)}, seconds=0.004)
    ceiling = arithmetic.rate_ceiling(0.004, 60, arithmetic.updates_per_step(16_800, 1000))
    assert abs(ceiling - 1 / (60 * 0.004) * 16_800 / 15_800) < 1e-12
    assert "4.00 ms" in lines[0] and "49 torch.mm" in lines[0]
    assert f" {ceiling:10.1f} " in lines[1] and f" {ceiling / 2.5:10.3f} " in lines[2]
    assert len(bench.floor_notes({}, seconds=0.004)) == 2  # no SB3 rate measured: no ratio


def test_the_ceiling_is_the_control_rate_over_the_products():
    """At 60 Hz and one gradient step a step (1/60 simulated s), products taking 1/120 wall s a
    step cap a run at 2 simulated s per wall s; two gradient steps a step halve it. Timing them
    leaves torch's thread count as it was."""
    assert arithmetic.rate_ceiling(1 / 120, 60) == 2.0
    assert arithmetic.rate_ceiling(1 / 120, 60, updates_per_step=2) == 1.0
    threads = torch.get_num_threads()
    products = arithmetic.gradient_step_products(53, 20, (32, 32), batch_size=8)
    assert 0 < arithmetic.products_seconds(products, repeats=2, rounds=1) < 1
    assert torch.get_num_threads() == threads
