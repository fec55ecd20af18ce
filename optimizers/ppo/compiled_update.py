"""PPO's update compiled: ``PPOConfig.compile_update``, off by default.

An update of rl-zoo3's settings is 2,560 gradient steps of 64 samples (10 epochs of 16,384),
each a few hundred small tensor operations: PyTorch's per-operation overhead, not arithmetic,
is most of its time, and it runs on one core while the environments wait for the new policy.
:class:`CompiledUpdatePPO` is SB3's ``PPO`` with ``train`` replaced by the same loop (a copy of
stable-baselines3 2.9.2's ``PPO.train``, for the settings :class:`~optimizers.ppo.PPOConfig` allows: no value
clipping, no target KL, continuous actions) whose whole gradient step is one ``torch.compile``'d
function (:func:`gradient_step`): the minibatch loss from the policy's action distribution to the
clipped surrogate, value and entropy terms and the approximate KL; its gradient
(``torch.func.grad``); ``clip_grad_norm_``'s clipping; and Adam's step, on the optimizer's own
state. TorchInductor fuses that into a few C++ kernels called once a step. The formulas are SB3's
and torch's (``Adam``'s single-tensor loop, which SB3's Adam is on a CPU without ``fused``); only
how they are computed changes, so compiled kernels round differently from eager PyTorch: a run's
numbers are not the eager run's, but one seed still gives one result (and a resumed run the
uninterrupted one's: the kernels are compiled again, from the same graph). Run eagerly, the step
ends where SB3's own loop does, bit for bit (``tests/test_ppo.py``). On x86-64 the kernels are
AVX2's, built for ``x86-64-v3``, whatever vectors the host has (:data:`PORTABLE_KERNELS`), so
that a seed's numbers should not change between AVX2 and AVX-512 machines of one vendor.

It needs a C++ compiler (``g++``, or ``$CXX``) and the Python headers at run time; a model's first
update pays the compiling (seconds with TorchInductor's disk cache warm; about half a minute
cold), later ones reuse it. ``dynamic=False``: each minibatch shape gets its own kernels (a smaller
last minibatch one more compiling), and each model its own compiled function
(:func:`compile_gradient_step`), so a run's numbers do not depend on what the process compiled
before. (What compiling the loss alone gave, and the history of this option: docs/benchmarks.md
and CHANGELOG.md.)
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import stable_baselines3
import torch
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.distributions import DiagGaussianDistribution
from stable_baselines3.common.policies import ActorCriticPolicy
from stable_baselines3.common.utils import explained_variance
from torch.distributions import Normal
from torch.nn import functional as F

from optimizers.common import adam_state, adam_step, compile_step
# the compiled step's kernels, shared with SAC's (PPOConfig, the bench and the tests read them here)
from optimizers.common import KERNELS, PORTABLE_KERNELS, cpp_compiler, kernel_options  # noqa: F401

SB3_VERSION = "2.9.2"
"""The stable-baselines3 whose ``PPO.train`` loop :meth:`CompiledUpdatePPO.train` copies (pinned in
constraints.txt; ``tests/test_ppo.py`` checks the copy, run eagerly, against SB3's own, bit for bit)."""

TORCH_VERSION = "2.13.0"
"""The torch whose ``Adam`` (single-tensor loop) and ``clip_grad_norm_`` :func:`gradient_step`
writes out (pinned in constraints.txt; the same test compares them)."""

STATISTICS = ("policy_gradient_loss", "clip_fraction", "value_loss", "entropy_loss", "approx_kl", "loss")
"""What a gradient step returns, in this order, as one detached tensor: SB3's logged values."""


def evaluate_actions(policy: Any, observations: torch.Tensor,
                     actions: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """SB3 2.9.2 ``ActorCriticPolicy.evaluate_actions`` for a ``Box`` action space (its diagonal
    Gaussian), operation for operation, without storing the distribution on the policy: that
    side effect is what ``torch.func.grad`` cannot trace through ``torch.compile``."""
    latent_pi, latent_vf = policy.mlp_extractor(policy.extract_features(observations))
    mean_actions = policy.action_net(latent_pi)
    # validate_args=False: what torch.compile sets for every distribution, stated here so the trace
    # does not depend on it (the values are the same: validation only checks them)
    distribution = Normal(mean_actions, torch.ones_like(mean_actions) * policy.log_std.exp(), validate_args=False)
    return policy.value_net(latent_vf), distribution.log_prob(actions).sum(dim=1), distribution.entropy().sum(dim=1)


def minibatch_loss(policy: Any, observations: torch.Tensor, actions: torch.Tensor, advantages: torch.Tensor,
                   old_log_prob: torch.Tensor, returns: torch.Tensor, clip_range: float | torch.Tensor, ent_coef: float,
                   vf_coef: float, normalize_advantage: bool) -> tuple[torch.Tensor, torch.Tensor]:
    """SB3 2.9.2 ``PPO.train``'s loss of one minibatch, operation for operation: the loss, and
    :data:`STATISTICS`, the values SB3 logs, as one detached tensor (read once an update instead of
    six times a step). ``clip_range`` may be a 0-d float64 tensor (an input of the compiled step,
    so that a schedule does not recompile it): it is rounded to float32 where it meets the
    float32 ratio, as SB3's Python float is."""
    values, log_prob, entropy = evaluate_actions(policy, observations, actions)
    values = values.flatten()
    if normalize_advantage:
        advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
    ratio = torch.exp(log_prob - old_log_prob)
    policy_loss_1 = advantages * ratio
    policy_loss_2 = advantages * torch.clamp(ratio, 1 - clip_range, 1 + clip_range)
    policy_loss = -torch.min(policy_loss_1, policy_loss_2).mean()
    clip_fraction = torch.mean((torch.abs(ratio - 1) > clip_range).float())
    value_loss = F.mse_loss(returns, values)
    entropy_loss = -torch.mean(entropy)
    loss = policy_loss + ent_coef * entropy_loss + vf_coef * value_loss
    with torch.no_grad():
        log_ratio = log_prob - old_log_prob
        approx_kl = torch.mean((torch.exp(log_ratio) - 1) - log_ratio)
    statistics = torch.stack([policy_loss, clip_fraction, value_loss, entropy_loss, approx_kl, loss]).detach()
    return loss, statistics


class _MinibatchLoss(torch.nn.Module):
    """:func:`minibatch_loss` as a module's ``forward``, so that ``torch.func.functional_call`` runs it
    on parameters passed in (``policy.<name>``) instead of the policy's own."""

    def __init__(self, policy: torch.nn.Module) -> None:
        super().__init__()
        self.policy = policy

    def forward(self, *batch: Any) -> tuple[torch.Tensor, torch.Tensor]:
        return minibatch_loss(self.policy, *batch)


def gradient_step(loss: _MinibatchLoss, names: Sequence[str], parameters: list[torch.Tensor],
                  exp_avgs: list[torch.Tensor], exp_avg_sqs: list[torch.Tensor], steps: list[torch.Tensor],
                  lr: torch.Tensor, batch: tuple[torch.Tensor, ...], settings: tuple[Any, ...],
                  max_grad_norm: float, betas: tuple[float, float], eps: float) -> torch.Tensor:
    """One of SB3's gradient steps, in place on the parameters and Adam's state: the loss's
    gradient (``torch.func.grad`` of :func:`minibatch_loss`; SB3: ``loss.backward()``), clipped as
    ``torch.nn.utils.clip_grad_norm_`` clips (its foreach path), and Adam's step as
    ``torch.optim.Adam``'s single-tensor loop takes it (no weight decay, amsgrad or maximize), its
    scalars as float64 tensors where Adam uses Python floats, so that ``lr`` and the step count are
    inputs, not constants compiled in. Returns :data:`STATISTICS`."""

    def loss_of(weights: list[torch.Tensor]) -> tuple[torch.Tensor, torch.Tensor]:
        return torch.func.functional_call(loss, dict(zip(names, weights)), (*batch, *settings))

    grads, statistics = torch.func.grad(loss_of, has_aux=True)(parameters)
    total_norm = torch.linalg.vector_norm(torch.stack(torch._foreach_norm(grads, 2)), 2)
    clip_coef_clamped = torch.clamp(max_grad_norm / (total_norm + 1e-6), max=1.0)
    grads = torch._foreach_mul(grads, clip_coef_clamped)
    adam_step(parameters, grads, exp_avgs, exp_avg_sqs, steps, lr, betas, eps)
    return statistics


def compile_gradient_step(kernels: str = "portable") -> Callable[..., torch.Tensor]:
    """:func:`gradient_step` through ``torch.compile``, for one model, as one graph, its kernels
    as :func:`~optimizers.common.contract.compiled_step.kernel_options` builds them for ``kernels``
    (one of :data:`KERNELS`): :func:`optimizers.common.compile_step` says why a copy a model, one
    compile process and ``fullgraph=True``."""
    return compile_step(gradient_step, kernels)


class CompiledUpdatePPO(PPO):
    """SB3's ``PPO``, its update's gradient step compiled (see the module's docstring).

    Everything but ``train`` is SB3's: rollouts, the buffer, saving and loading (a model saved
    by it loads with ``PPO.load``; the compiled function is not saved). Adam's state is the
    optimizer's own (``optimizer.state``), so a saved model resumes with it. The kernels use the
    torch thread count in force at the first update (``PPOTrainer`` sets 1). What the copy does
    not compute is refused (:meth:`_check_copied`), when the model is set up and at every update
    (loading a model replaces its optimizer's settings after it is set up)."""

    kernels = "portable"
    """How its kernels are built (:func:`kernel_options`); :class:`NativeKernelsPPO`: ``"native"``."""

    def _setup_model(self) -> None:
        super()._setup_model()
        self._check_copied()
        for package, version, copied in ((stable_baselines3, SB3_VERSION, "SB3's PPO.train"),
                                         (torch, TORCH_VERSION, "torch's Adam and clip_grad_norm_")):
            if package.__version__.split("+")[0] != version:
                warnings.warn(f"CompiledUpdatePPO's gradient step copies {copied} of {package.__name__} {version}; "
                              f"this is {package.__version__}, whose may differ (tests/test_ppo.py compares them)",
                              stacklevel=2)
        self.step_function = self.gradient_step()

    def _check_copied(self) -> None:
        """Refuses what :func:`gradient_step` does not compute as SB3 and torch would."""
        policy = self.policy
        if (self.clip_range_vf is not None or self.target_kl is not None or self.use_sde
                or not isinstance(self.action_space, spaces.Box) or not isinstance(policy, ActorCriticPolicy)
                or not isinstance(policy.action_dist, DiagGaussianDistribution) or policy.share_features_extractor is not True
                or any(getattr(type(policy), name) is not getattr(ActorCriticPolicy, name)
                       for name in ("evaluate_actions", "extract_features", "_get_action_dist_from_latent"))):
            raise ValueError("CompiledUpdatePPO copies PPO.train without value clipping, target KL or gSDE, for Box "
                             "actions and SB3's ActorCriticPolicy as it is (a diagonal Gaussian, one shared features "
                             "extractor); use SB3's PPO for those")
        optimizer = policy.optimizer
        group = optimizer.param_groups[0]
        if (not isinstance(optimizer, torch.optim.Adam) or len(optimizer.param_groups) != 1 or group["weight_decay"]
                or group["amsgrad"] or group["maximize"] or group["fused"] or group["foreach"] or group["capturable"]
                or group["differentiable"]
                or {id(p) for p in group["params"]} != {id(p) for p in policy.parameters()}
                or not all(p.requires_grad for p in group["params"])):
            raise ValueError("CompiledUpdatePPO takes Adam's step itself, as torch's single-tensor Adam does: one "
                             "parameter group holding every parameter of the policy, each trained, and no weight "
                             "decay, amsgrad, maximize, fused, foreach, capturable or differentiable")

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "step_function"]

    def gradient_step(self) -> Callable[..., torch.Tensor]:
        """The gradient step ``train`` calls, made once a model: compiled."""
        return compile_gradient_step(self.kernels)

    def _adam_state(self) -> tuple[list[torch.Tensor], ...]:
        """The parameters (detached: updated in place) and Adam's moments and step counts, from
        ``optimizer.state`` (:func:`optimizers.common.adam_state`)."""
        optimizer = self.policy.optimizer
        return ([p.detach() for p in optimizer.param_groups[0]["params"]], *adam_state(optimizer))

    def train(self) -> None:
        """stable-baselines3 2.9.2's ``PPO.train``, each gradient step one call of :meth:`gradient_step`."""
        self._check_copied()
        step_of = self.step_function
        self.policy.set_training_mode(True)
        self._update_learning_rate(self.policy.optimizer)
        clip_range = self.clip_range(self._current_progress_remaining)  # type: ignore[operator]
        group = self.policy.optimizer.param_groups[0]
        name_of = {id(p): f"policy.{name}" for name, p in self.policy.named_parameters()}
        names = [name_of[id(p)] for p in group["params"]]  # in Adam's order, as _adam_state gives them
        loss = _MinibatchLoss(self.policy)
        state = self._adam_state()
        # inputs, not constants compiled in: a schedule would otherwise recompile the step every update
        lr, clip = (torch.tensor(value, dtype=torch.float64) for value in (group["lr"], clip_range))
        steps: list[torch.Tensor] = []
        for _ in range(self.n_epochs):
            epoch: list[torch.Tensor] = []
            for data in self.rollout_buffer.get(self.batch_size):
                normalize = self.normalize_advantage and len(data.advantages) > 1
                batch = (data.observations, data.actions, data.advantages, data.old_log_prob, data.returns)
                settings = (clip, self.ent_coef, self.vf_coef, normalize)
                epoch.append(step_of(loss, names, *state, lr, batch, settings, self.max_grad_norm, group["betas"],
                                     group["eps"]))
            self._n_updates += 1
            steps += epoch
        # the same records as SB3's, from the same float32 values (approx_kl: the last epoch's)
        policy_loss, clip_fraction, value_loss, entropy_loss, _, last_loss = torch.stack(steps).numpy().T
        explained_var = explained_variance(self.rollout_buffer.values.flatten(), self.rollout_buffer.returns.flatten())
        self.logger.record("train/entropy_loss", np.mean(entropy_loss.tolist()))
        self.logger.record("train/policy_gradient_loss", np.mean(policy_loss.tolist()))
        self.logger.record("train/value_loss", np.mean(value_loss.tolist()))
        self.logger.record("train/approx_kl", np.mean(list(torch.stack(epoch)[:, 4].numpy())))
        self.logger.record("train/clip_fraction", np.mean(clip_fraction.tolist()))
        self.logger.record("train/loss", last_loss[-1].item())
        self.logger.record("train/explained_variance", explained_var)
        if hasattr(self.policy, "log_std"):
            self.logger.record("train/std", torch.exp(self.policy.log_std).mean().item())
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/clip_range", clip_range)


class NativeKernelsPPO(CompiledUpdatePPO):
    """:class:`CompiledUpdatePPO` with TorchInductor's own kernels (``compile_kernels="native"``)."""

    kernels = "native"
