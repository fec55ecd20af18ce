"""The arithmetic floor of SAC's update: the matrix products of one gradient step, timed alone.

Issue 47 asks SAC's training at rl-zoo3's update-to-data ratio to run at 4x SB3's speed, and where
the time goes. A cProfile (docs/benchmarks.md) puts four fifths of SB3's ``learn`` in ``SAC.train``,
but cannot tell how much of its forward and backward passes is arithmetic and how much is the
Python and dispatch around it, which :mod:`~optimizers.sac.compiled_update` removes. This module
answers that: :func:`gradient_step_products` lists the matrix products one gradient step cannot do
without (the fewest the step's formulas need: SB3 computes more, the critics' weight gradients of the
actor's loss, which it then throws away), and :func:`products_seconds` times them alone with
``torch.mm`` on one thread, as the trainer runs (``torch.set_num_threads(1)``). Everything else the
step does (activations, losses, Adam, the Polyak average, sampling the buffer) is left out, so the
time is a floor for the update as SB3 and :mod:`~optimizers.sac.compiled_update` lay it out, one
product at a time in float32 on one thread. It is not a floor for every layout: stacking
products that share a weight (the two critics' batches, the actor on the observations and the
next observations) into fewer, larger ones runs the same multiply-adds faster (on the loaded
machine, one (128, 256) x (256, 256) product took 255 µs where two of (64, 256) took 308 µs), so
an update written that way could go below it by that margin, not by a multiple.

From it, :func:`rate_ceiling`: the simulated seconds per wall second a run could reach if every
gradient step took only its products and collecting the steps cost nothing (the random warm-up
steps before the first update, which take none, counted in). The bench prints it
beside SB3's rate (``humanoid-crawl bench --only sac``): their ratio bounds what any speed-up of the
update can give at that ratio of updates to data.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import torch

Product = tuple[int, int, int]
"""``(m, k, n)``: an (m, k) matrix times a (k, n) one, ``m x k x n`` multiply-adds."""


@dataclass(frozen=True)
class Linear:
    """A linear layer ``inputs -> outputs`` on a batch, and which of its gradients a pass needs."""

    inputs: int
    outputs: int

    def forward(self, batch: int) -> Product:
        return (batch, self.inputs, self.outputs)

    def input_gradient(self, batch: int) -> Product:
        return (batch, self.outputs, self.inputs)

    def weight_gradient(self, batch: int) -> Product:
        return (self.outputs, batch, self.inputs)


def mlp(inputs: int, hidden: Sequence[int], heads: Sequence[int]) -> tuple[list[Linear], list[Linear]]:
    """SB3's MLP: the hidden layers ``inputs -> hidden[0] -> ...`` (ReLU between), and the output
    heads on the last hidden layer (the actor: ``mu`` and ``log_std``; a critic: its one Q value)."""
    sizes = [inputs, *hidden]
    return [Linear(a, b) for a, b in zip(sizes, sizes[1:])], [Linear(sizes[-1], h) for h in heads]


def _forward(body: list[Linear], heads: list[Linear], batch: int) -> list[Product]:
    return [layer.forward(batch) for layer in (*body, *heads)]


def _backward(body: list[Linear], heads: list[Linear], batch: int, weights: bool,
              first_input: int = 0) -> list[Product]:
    """The products of one backward pass: every layer's input gradient but the first layer's, of
    which only its last ``first_input`` columns (the critic's input ends with the actor's action,
    the one input the actor's loss differentiates), and every weight gradient when ``weights``."""
    products = []
    for layer in (*heads, *body[::-1]):
        if weights:
            products.append(layer.weight_gradient(batch))
        if layer is not body[0]:
            products.append(layer.input_gradient(batch))
        elif first_input:
            products.append((batch, layer.outputs, first_input))
    return products


def gradient_step_products(observation_dim: int, action_dim: int, net_arch: Sequence[int] = (256, 256),
                           batch_size: int = 64, critics: int = 2) -> list[Product]:
    """The matrix products of one gradient step of SB3 2.9.2's ``SAC.train``, at their fewest:

    1. the actor on the batch's observations, once: its log-probabilities feed the entropy
       coefficient's loss, its actions the actor's loss (SB3 computes it once, as the actor does
       not change in between; :func:`~optimizers.sac.compiled_update.gradient_step` computes it
       twice, once without gradients, 4 products more);
    2. the actor on the next observations and the ``critics`` target critics on them, no gradient
       (the target);
    3. the critics on the batch, forward and backward to their weights (the critics' loss);
    4. the (updated) critics on the actor's actions, backward to the actor's weights through the
       critics' action inputs, not to the critics' weights (the actor's loss).

    ``tests/test_sac_arithmetic.py`` checks that SB3's own ``SAC.train`` does every one of them
    and, besides, exactly :func:`sb3_extra_products`."""
    actor = mlp(observation_dim, net_arch, (action_dim, action_dim))
    critic = mlp(observation_dim + action_dim, net_arch, (1,))
    b = batch_size
    products = _forward(*actor, b) + _forward(*actor, b) + critics * _forward(*critic, b)
    products += critics * (_forward(*critic, b) + _backward(*critic, b, weights=True))
    products += critics * (_forward(*critic, b) + _backward(*critic, b, weights=False, first_input=action_dim))
    products += _backward(*actor, b, weights=True)
    return products


def sb3_extra_products(observation_dim: int, action_dim: int, net_arch: Sequence[int] = (256, 256),
                       batch_size: int = 64, critics: int = 2) -> tuple[list[Product], list[Product]]:
    """What SB3 2.9.2's ``SAC.train`` computes beyond :func:`gradient_step_products`, as (products
    it adds, products of the floor it widens): the actor's loss's backward pass also takes each
    critic's weight gradients (which the critics' next ``zero_grad`` throws away), and takes the
    critic's first-layer input gradient for the whole input (observation and action), where the
    floor takes the action's columns only."""
    body, heads = mlp(observation_dim + action_dim, net_arch, (1,))
    added = critics * [layer.weight_gradient(batch_size) for layer in (*heads, *body[::-1])]
    first = body[0]
    widened = critics * [(batch_size, first.outputs, first.inputs)]
    return added, widened


def multiply_adds(products: Sequence[Product]) -> int:
    """The multiply-adds of ``products``."""
    return sum(m * k * n for m, k, n in products)


def products_seconds(products: Sequence[Product], repeats: int = 200, rounds: int = 7) -> float:
    """Wall seconds one pass over ``products`` takes with ``torch.mm`` in float32 on one thread,
    into preallocated outputs: the fastest of ``rounds`` rounds of ``repeats`` passes, over
    ``repeats`` (the least disturbed; the machine is shared). The thread count is restored after."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        generator = torch.Generator().manual_seed(0)
        operands = [(torch.randn(m, k, generator=generator), torch.randn(k, n, generator=generator),
                     torch.empty(m, n)) for m, k, n in products]
        for a, b, out in operands:  # warm the kernels and the caches once
            torch.mm(a, b, out=out)
        best = float("inf")
        for _ in range(rounds):
            start = time.perf_counter()
            for _ in range(repeats):
                for a, b, out in operands:
                    torch.mm(a, b, out=out)
            best = min(best, (time.perf_counter() - start) / repeats)
        return best
    finally:
        torch.set_num_threads(threads)


def rate_ceiling(step_seconds: float, control_hz: float, updates_per_step: float = 1.0) -> float:
    """Simulated s per wall s of a run whose every gradient step took ``step_seconds`` and whose
    steps cost nothing else: a control step is ``1 / control_hz`` simulated s, and takes
    ``updates_per_step`` gradient steps on average (rl-zoo3's ratio, 1, after the warm-up:
    :func:`updates_per_step`)."""
    return 1.0 / (control_hz * updates_per_step * step_seconds)


def updates_per_step(steps: int, learning_starts: int, ratio: float = 1.0) -> float:
    """Gradient steps per control step over a run of ``steps`` steps, the first
    ``learning_starts`` of them random and without updates, ``ratio`` gradient steps a step after."""
    return ratio * max(0, steps - learning_starts) / steps
