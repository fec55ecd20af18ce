"""PPO's update with its minibatch loss compiled: ``PPOConfig.compile_loss``, off by default.

An update of rl-zoo3's settings is 2,560 gradient steps of 64 samples (10 epochs of
16,384), each a few hundred small tensor operations: PyTorch's per-operation overhead, not
arithmetic, is most of its time, and it runs on one core while the environments wait for
the new policy. :class:`CompiledLossPPO` is SB3's ``PPO`` with ``train`` replaced by the same
loop (a copy of stable-baselines3 2.9.2's ``PPO.train``, for the settings :class:`PPOConfig`
allows: no value clipping, no target KL, continuous actions) whose minibatch loss, from the
policy's ``evaluate_actions`` to the clipped surrogate, value and entropy terms and the
approximate KL, is one ``torch.compile``'d function (forward and backward fused by
TorchInductor into a few C++ kernels). The backward call, gradient clipping and Adam stay as
SB3 has them. What changes is only how the same formulas are computed, so compiled kernels
round differently from eager PyTorch: a run's numbers are not the eager run's, but one seed
still gives one result (and a resumed run the uninterrupted one's: the kernels are compiled
again, from the same graph).

It needs a C++ compiler (``g++``, or ``$CXX``) and the Python headers at run time; a model's
first update pays the compiling (1 to 3 s more than the later updates in the runs measured
here, with TorchInductor's disk cache warm; more with it cold), later ones reuse it.
``dynamic=False``: each minibatch shape gets its own kernels (a smaller last minibatch one
more compiling), and each model its own compiled function
(:func:`compile_minibatch_loss`), so a run's numbers do not depend on what the process
compiled before.
"""

from __future__ import annotations

import os
import shutil
import types
import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
import stable_baselines3
import torch
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.utils import explained_variance
from torch.nn import functional as F

SB3_VERSION = "2.9.2"
"""The stable-baselines3 whose ``PPO.train`` loop :meth:`CompiledLossPPO.train` copies (pinned in
constraints.txt; ``tests/test_ppo.py`` checks the copy, run eagerly, against SB3's own, bit for bit)."""


def cpp_compiler() -> str | None:
    """The C++ compiler TorchInductor would call (``$CXX``, else ``g++``), if it is installed."""
    return shutil.which(os.environ.get("CXX") or "g++")


def minibatch_loss(policy: Any, observations: torch.Tensor, actions: torch.Tensor, advantages: torch.Tensor,
                   old_log_prob: torch.Tensor, returns: torch.Tensor, clip_range: float, ent_coef: float,
                   vf_coef: float, normalize_advantage: bool) -> tuple[torch.Tensor, torch.Tensor]:
    """SB3 2.9.2 ``PPO.train``'s loss of one minibatch, operation for operation: the loss, and
    the statistics SB3 logs (policy loss, clip fraction, value loss, entropy loss, approximate
    KL) as one detached tensor, read once a step instead of five times."""
    values, log_prob, entropy = policy.evaluate_actions(observations, actions)
    values = values.flatten()
    if normalize_advantage:
        advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
    ratio = torch.exp(log_prob - old_log_prob)
    policy_loss_1 = advantages * ratio
    policy_loss_2 = advantages * torch.clamp(ratio, 1 - clip_range, 1 + clip_range)
    policy_loss = -torch.min(policy_loss_1, policy_loss_2).mean()
    clip_fraction = torch.mean((torch.abs(ratio - 1) > clip_range).float())
    value_loss = F.mse_loss(returns, values)
    entropy_loss = -torch.mean(-log_prob) if entropy is None else -torch.mean(entropy)
    loss = policy_loss + ent_coef * entropy_loss + vf_coef * value_loss
    with torch.no_grad():
        log_ratio = log_prob - old_log_prob
        approx_kl = torch.mean((torch.exp(log_ratio) - 1) - log_ratio)
    statistics = torch.stack([policy_loss, clip_fraction, value_loss, entropy_loss, approx_kl]).detach()
    return loss, statistics


def compile_minibatch_loss() -> Callable[..., tuple[torch.Tensor, torch.Tensor]]:
    """:func:`minibatch_loss` through ``torch.compile``, for one model.

    Each call compiles a copy with its own code object. Dynamo keeps its compiled versions per
    code object, and past ``recompile_limit`` (8) versions it runs the function eagerly, without
    a word; one model needs one version a minibatch shape, while a process that trains many
    models (a sweep, a comparison's runs one after another) would pass the limit with one
    shared function, and its later runs would get eager numbers. With a copy each, no run's
    numbers depend on what the process compiled before. (TorchInductor's disk cache still
    spares the compiling itself when the same graph was compiled before.) One compile process,
    this one, unless ``TORCHINDUCTOR_COMPILE_THREADS`` says otherwise: TorchInductor's default,
    one compile process a core, left the rollouts slower beside it."""
    function = types.FunctionType(minibatch_loss.__code__.replace(), minibatch_loss.__globals__,
                                  minibatch_loss.__name__)
    options = {} if "TORCHINDUCTOR_COMPILE_THREADS" in os.environ else {"compile_threads": 1}
    return torch.compile(function, dynamic=False, options=options)


class CompiledLossPPO(PPO):
    """SB3's ``PPO``, its update's minibatch loss compiled (see the module's docstring).

    Everything but ``train`` is SB3's: rollouts, the buffer, saving and loading (a model saved
    by it loads with ``PPO.load``; the compiled function is not saved). The kernels use the torch
    thread count in force at the first update (``PPOTrainer`` sets 1)."""

    def _setup_model(self) -> None:
        super()._setup_model()
        if self.clip_range_vf is not None or self.target_kl is not None or isinstance(self.action_space, spaces.Discrete):
            raise ValueError("CompiledLossPPO copies PPO.train without value clipping, target KL or discrete "
                             "actions; use SB3's PPO for those")
        if stable_baselines3.__version__ != SB3_VERSION:
            warnings.warn(f"CompiledLossPPO.train is a copy of stable-baselines3 {SB3_VERSION}'s PPO.train; this is "
                          f"{stable_baselines3.__version__}, whose loop may differ (tests/test_ppo.py compares them)",
                          stacklevel=2)
        self.loss_function = self.minibatch_loss()

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "loss_function"]

    def minibatch_loss(self) -> Callable[..., tuple[torch.Tensor, torch.Tensor]]:
        """The loss function ``train`` calls, made once a model: compiled."""
        return compile_minibatch_loss()

    def train(self) -> None:
        """stable-baselines3 2.9.2's ``PPO.train``, the minibatch loss from :meth:`minibatch_loss`."""
        loss_of = self.loss_function
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        clip_range = self.clip_range(self._current_progress_remaining)  # type: ignore[operator]
        steps: list[torch.Tensor] = []
        for _ in range(self.n_epochs):
            epoch: list[torch.Tensor] = []
            for data in self.rollout_buffer.get(self.batch_size):
                normalize = self.normalize_advantage and len(data.advantages) > 1
                loss, statistics = loss_of(self.policy, data.observations, data.actions, data.advantages,
                                           data.old_log_prob, data.returns, clip_range, self.ent_coef,
                                           self.vf_coef, normalize)
                epoch.append(statistics)
                self.policy.optimizer.zero_grad()
                loss.backward()
                torch.nn.utils.clip_grad_norm_(self.policy.parameters(), self.max_grad_norm)
                self.policy.optimizer.step()
            self._n_updates += 1
            steps += epoch
        # the same records as SB3's, from the same float32 values (approx_kl: the last epoch's)
        policy_loss, clip_fraction, value_loss, entropy_loss, _ = torch.stack(steps).numpy().T
        explained_var = explained_variance(self.rollout_buffer.values.flatten(), self.rollout_buffer.returns.flatten())
        self.logger.record("train/entropy_loss", np.mean(entropy_loss.tolist()))
        self.logger.record("train/policy_gradient_loss", np.mean(policy_loss.tolist()))
        self.logger.record("train/value_loss", np.mean(value_loss.tolist()))
        self.logger.record("train/approx_kl", np.mean(list(torch.stack(epoch)[:, 4].numpy())))
        self.logger.record("train/clip_fraction", np.mean(clip_fraction.tolist()))
        self.logger.record("train/loss", loss.item())
        self.logger.record("train/explained_variance", explained_var)
        if hasattr(self.policy, "log_std"):
            self.logger.record("train/std", torch.exp(self.policy.log_std).mean().item())
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/clip_range", clip_range)
