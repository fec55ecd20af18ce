"""SAC's update compiled: ``SACConfig.compile_update``, off by default.

At rl-zoo3's ratio SAC takes one gradient step per environment step, and a step is three
optimisers' worth of small tensor operations (the entropy coefficient's, the two critics', the
actor's, then the target critics' Polyak average): a cProfile of SB3's SAC on this env (2,000
steps, docs/benchmarks.md) found four fifths of the time in ``SAC.train``, a good part of it
per-operation overhead around small tensors (Adam's Python loop, ``nn.Module`` calls, training-mode
switches, the Polyak loop) beside the backward passes and matrix products.

:class:`CompiledUpdateSAC` is SB3's ``SAC`` with ``train`` replaced by the same loop (a copy of
stable-baselines3 2.9.2's ``SAC.train`` for the settings :class:`~optimizers.sac.SACConfig` allows:
no gSDE, no n-step returns, MLP networks without batch norm) whose whole gradient step is one
``torch.compile``'d function (:func:`gradient_step`): the entropy coefficient's loss, gradient and
Adam step; the target from the target critics; the critics' loss, gradient and Adam step; the
actor's loss (through the updated critics), gradient and Adam step; and the Polyak update of the
target critics, all in place on the networks' own tensors and the optimisers' own state. The
formulas are SB3's and torch's (``Adam``'s single-tensor loop, which SB3's Adam is on a CPU); the
Gaussian noise of the two actions a step samples is drawn outside the graph, in SB3's order from
torch's global generator, and passed in, so the compiled step draws the very numbers SB3 would.
Compiled kernels round otherwise than eager PyTorch, so a compiled run's numbers are not the eager
run's, but one seed gives one result; run eagerly, the step ends where SB3's own does, bit for bit
(``tests/test_sac_compiled_update.py``). On x86-64 the kernels are AVX2's, built for ``x86-64-v3``
(:data:`PORTABLE_KERNELS`), as PPO's compiled update builds them.

It needs a C++ compiler (``g++``, or ``$CXX``); a model's first update pays the compiling.
``dynamic=False``: one batch shape, so one set of kernels a model (:func:`compile_gradient_step`
compiles a copy for each model, as PPO's does, so that a run's numbers do not depend on what the
process compiled before).
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import stable_baselines3
import torch
from stable_baselines3 import SAC
from stable_baselines3.common.distributions import SquashedDiagGaussianDistribution
from stable_baselines3.sac.policies import LOG_STD_MAX, LOG_STD_MIN, Actor, SACPolicy
from torch.nn import functional as F

from optimizers.common import adam_state, adam_step, compile_step
# the compiled step's kernels, PPO's (SACConfig, the bench and the tests read them here)
from optimizers.common import PORTABLE_KERNELS, cpp_compiler  # noqa: F401

SB3_VERSION = "2.9.2"
"""The stable-baselines3 whose ``SAC.train`` loop and actor :class:`CompiledUpdateSAC` copies
(pinned in constraints.txt; the test compares the copy, run eagerly, with SB3's own)."""
TORCH_VERSION = "2.13.0"
"""The torch whose ``Adam`` (single-tensor loop) and ``Normal`` :func:`gradient_step` writes out."""

STATISTICS = ("ent_coef", "ent_coef_loss", "critic_loss", "actor_loss")
"""What a gradient step returns, in this order, as one detached tensor: the values SB3 logs
(``ent_coef_loss`` 0 when the coefficient is fixed)."""

_GAUSSIAN_LOG_NORMALIZER = math.log(math.sqrt(2 * math.pi))


def action_log_prob(actor: Actor, observations: torch.Tensor,
                    noise: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """SB3 2.9.2 ``Actor.action_log_prob`` (no gSDE) with its Gaussian noise given, operation for
    operation: the squashed action ``tanh(mean + noise x std)`` and its log-probability,
    ``Normal.log_prob`` summed over the action minus ``sum(log(1 - action^2 + 1e-6))``. The noise is
    what ``Normal.rsample`` draws (``torch.empty(shape).normal_()``: :func:`draw_noise`)."""
    features = actor.extract_features(observations, actor.features_extractor)
    latent_pi = actor.latent_pi(features)
    mean_actions = actor.mu(latent_pi)
    log_std = torch.clamp(actor.log_std(latent_pi), LOG_STD_MIN, LOG_STD_MAX)
    scale = torch.ones_like(mean_actions) * log_std.exp()
    gaussian_actions = mean_actions + noise * scale
    actions = torch.tanh(gaussian_actions)
    var = scale**2
    log_prob = -((gaussian_actions - mean_actions) ** 2) / (2 * var) - scale.log() - _GAUSSIAN_LOG_NORMALIZER
    log_prob = log_prob.sum(dim=1)
    log_prob = log_prob - torch.sum(torch.log(1 - actions**2 + 1e-6), dim=1)
    return actions, log_prob


def draw_noise(batch_size: int, action_dim: int) -> torch.Tensor:
    """The standard normal noise ``Normal.rsample`` draws for a batch of actions, from torch's
    global generator, as it draws it."""
    return torch.empty((batch_size, action_dim), dtype=torch.float32).normal_()


class _Networks(torch.nn.Module):
    """The actor, the critics and the target critics as one module, so that
    ``torch.func.functional_call`` runs any of them on tensors passed in (``actor.<name>``, ...)."""

    def __init__(self, actor: Actor, critic: torch.nn.Module, critic_target: torch.nn.Module) -> None:
        super().__init__()
        self.actor, self.critic, self.critic_target = actor, critic, critic_target

    def forward(self, what: str, *args: torch.Tensor) -> Any:
        if what == "actor":
            return action_log_prob(self.actor, *args)
        return (self.critic if what == "critic" else self.critic_target)(*args)


def gradient_step(networks: _Networks, names: tuple[Sequence[str], Sequence[str], Sequence[str]],
                  tensors: tuple[list[torch.Tensor], list[torch.Tensor], list[torch.Tensor]],
                  adam_states: tuple[tuple[list[torch.Tensor], ...], ...], log_ent_coef: torch.Tensor | None,
                  ent_coef_fixed: torch.Tensor | None, lrs: tuple[torch.Tensor, ...],
                  batch: tuple[torch.Tensor, ...], noises: tuple[torch.Tensor, torch.Tensor],
                  settings: tuple[float, float, float, bool], betas: tuple[float, float], eps: float) -> torch.Tensor:
    """One gradient step of SB3 2.9.2's ``SAC.train``, in place on the networks' parameters, the
    target critics, the entropy coefficient and the three Adam states.

    ``names``/``tensors``: the actor's, the critics' and the target critics' parameter names and
    tensors (detached), the first two in their Adam's order; ``adam_states``: (exp_avgs,
    exp_avg_sqs, steps) of the actor's, the critics' and (when learned) the entropy coefficient's
    Adam; ``lrs``: their step sizes, float64 0-d; ``batch``: observations, actions, next
    observations, dones, rewards (normalised as SB3 samples them); ``noises``: the Gaussian noise of
    the actor's action for the observations and for the next observations (:func:`draw_noise`, in
    that order); ``settings``: target entropy, gamma, tau and whether the target critics are
    updated this step. Returns :data:`STATISTICS`."""
    actor_names, critic_names, target_names = names
    actor_tensors, critic_tensors, target_tensors = tensors
    observations, actions, next_observations, dones, rewards = batch
    noise, next_noise = noises
    target_entropy, gamma, tau, update_target = settings
    actor = dict(zip(actor_names, actor_tensors))

    def call(parameters: dict[str, torch.Tensor], *args: Any) -> Any:
        return torch.func.functional_call(networks, parameters, args)

    # the entropy coefficient: its loss on the current actor's log-probabilities, detached
    with torch.no_grad():
        _, log_prob = call(actor, "actor", observations, noise)
    log_prob = log_prob.reshape(-1, 1)
    if log_ent_coef is not None:
        ent_coef = torch.exp(log_ent_coef.detach())

        def ent_coef_loss_of(value: torch.Tensor) -> torch.Tensor:
            return -(value * (log_prob + target_entropy).detach()).mean()

        grad, ent_coef_loss = torch.func.grad_and_value(ent_coef_loss_of)(log_ent_coef.detach())
        adam_step([log_ent_coef.detach()], [grad], *adam_states[2], lrs[2], betas, eps)
    else:
        ent_coef, ent_coef_loss = ent_coef_fixed, torch.zeros(())

    # the target: the target critics' smaller Q of the next action, less its entropy term
    with torch.no_grad():
        next_actions, next_log_prob = call(actor, "actor", next_observations, next_noise)
        next_q_values = torch.cat(call(dict(zip(target_names, target_tensors)), "critic_target", next_observations,
                                       next_actions), dim=1)
        next_q_values, _ = torch.min(next_q_values, dim=1, keepdim=True)
        next_q_values = next_q_values - ent_coef * next_log_prob.reshape(-1, 1)
        target_q_values = rewards + (1 - dones) * gamma * next_q_values

    def critic_loss_of(weights: list[torch.Tensor]) -> torch.Tensor:
        current_q_values = call(dict(zip(critic_names, weights)), "critic", observations, actions)
        return 0.5 * sum(F.mse_loss(current_q, target_q_values) for current_q in current_q_values)

    grads, critic_loss = torch.func.grad_and_value(critic_loss_of)(critic_tensors)
    adam_step(critic_tensors, grads, *adam_states[1], lrs[1], betas, eps)
    critic = dict(zip(critic_names, critic_tensors))  # updated in place: the actor's loss sees the new critics

    def actor_loss_of(weights: list[torch.Tensor]) -> torch.Tensor:
        actions_pi, log_prob_pi = call(dict(zip(actor_names, weights)), "actor", observations, noise)
        q_values_pi = torch.cat(call(critic, "critic", observations, actions_pi), dim=1)
        min_qf_pi, _ = torch.min(q_values_pi, dim=1, keepdim=True)
        return (ent_coef * log_prob_pi.reshape(-1, 1) - min_qf_pi).mean()

    grads, actor_loss = torch.func.grad_and_value(actor_loss_of)(actor_tensors)
    adam_step(actor_tensors, grads, *adam_states[0], lrs[0], betas, eps)

    if update_target:  # SB3's polyak_update: target x (1 - tau) + tau x critic
        with torch.no_grad():
            for target, source in zip(target_tensors, critic_tensors):
                target.mul_(1 - tau)
                target.add_(source, alpha=tau)
    return torch.stack([ent_coef.reshape(()), ent_coef_loss, critic_loss, actor_loss]).detach()


def compile_gradient_step(kernels: str = "portable") -> Callable[..., torch.Tensor]:
    """:func:`gradient_step` through ``torch.compile`` (``fullgraph=True``, ``dynamic=False``), a
    copy with its own code object for each model, one compile process unless
    ``TORCHINDUCTOR_COMPILE_THREADS`` says otherwise (:func:`optimizers.common.compile_step`, which
    PPO's compiled update uses too, says why); its kernels :data:`PORTABLE_KERNELS` on x86-64 with
    AVX2 or AVX-512 (``"portable"``), TorchInductor's own elsewhere or with ``"native"``."""
    return compile_step(gradient_step, kernels)


class CompiledUpdateSAC(SAC):
    """SB3's ``SAC``, its update's gradient step compiled (see the module's docstring).

    Everything but ``train`` is SB3's: rollouts, the replay buffer, the networks, the optimisers
    and their state (``optimizer.state``, which :mod:`optimizers.sac.checkpoint` saves as it saves
    SB3's). What the copy does not compute is refused (:meth:`_check_copied`) when the model is
    set up and at every update."""

    kernels = "portable"

    def _setup_model(self) -> None:
        super()._setup_model()
        self._check_copied()
        for package, version in ((stable_baselines3, SB3_VERSION), (torch, TORCH_VERSION)):
            if package.__version__.split("+")[0] != version:
                warnings.warn(f"CompiledUpdateSAC's gradient step copies {package.__name__} {version}'s; this is "
                              f"{package.__version__}, whose may differ (tests/test_sac_compiled_update.py compares "
                              f"them)", stacklevel=2)
        self.step_function = self.gradient_step()

    def gradient_step(self) -> Callable[..., torch.Tensor]:
        """The gradient step ``train`` calls, made once a model: compiled."""
        return compile_gradient_step(self.kernels)

    def _optimizers(self) -> list[torch.optim.Optimizer]:
        return [self.actor.optimizer, self.critic.optimizer] + (
            [self.ent_coef_optimizer] if self.ent_coef_optimizer is not None else [])

    def _check_copied(self) -> None:
        """Refuses what :func:`gradient_step` does not compute as SB3 and torch would."""
        policy = self.policy
        if (self.use_sde or not isinstance(policy, SACPolicy) or type(policy.actor) is not Actor
                or policy.share_features_extractor or self.batch_norm_stats or self.batch_norm_stats_target
                or getattr(self.replay_buffer, "n_steps", 1) != 1
                or not isinstance(self.actor.action_dist, SquashedDiagGaussianDistribution)
                or self.actor.action_dist.epsilon != 1e-6
                or any(getattr(type(self.actor), name) is not getattr(Actor, name)
                       for name in ("action_log_prob", "get_action_dist_params", "extract_features"))):
            raise ValueError("CompiledUpdateSAC copies SAC.train without gSDE or n-step returns, for SB3's SACPolicy "
                             "and Actor as they are (no shared features extractor, no batch norm); use SB3's SAC "
                             "for those")
        for optimizer, module in zip(self._optimizers(), (self.actor, self.critic, None)):
            group = optimizer.param_groups[0]
            own = list(module.parameters()) if module is not None else [self.log_ent_coef]
            if (not isinstance(optimizer, torch.optim.Adam) or len(optimizer.param_groups) != 1
                    or group["weight_decay"] or group["amsgrad"] or group["maximize"] or group["fused"]
                    or group["foreach"] or group["capturable"] or group["differentiable"]
                    or {id(p) for p in group["params"]} != {id(p) for p in own}):
                raise ValueError("CompiledUpdateSAC takes Adam's steps itself, as torch's single-tensor Adam does: one "
                                 "parameter group a network, and no weight decay, amsgrad, maximize, fused, foreach, "
                                 "capturable or differentiable")

    def _excluded_save_params(self) -> list[str]:
        return [*super()._excluded_save_params(), "step_function", "_networks"]

    def train(self, gradient_steps: int, batch_size: int = 64) -> None:
        """stable-baselines3 2.9.2's ``SAC.train``, each gradient step one call of :meth:`gradient_step`."""
        self._check_copied()
        step_of = self.step_function
        self.policy.set_training_mode(True)
        optimizers = self._optimizers()
        self._update_learning_rate(optimizers)
        if getattr(self, "_networks", None) is None:  # one module a model: the compiled step is traced for it once
            self._networks = _Networks(self.actor, self.critic, self.critic_target)
        networks = self._networks
        name_of = {id(p): f"{prefix}.{name}" for prefix, module in
                   (("actor", self.actor), ("critic", self.critic), ("critic_target", self.critic_target))
                   for name, p in module.named_parameters()}
        ordered = [optimizers[0].param_groups[0]["params"], optimizers[1].param_groups[0]["params"],
                   list(self.critic_target.parameters())]
        names = tuple([name_of[id(p)] for p in params] for params in ordered)
        tensors = tuple([p.detach() for p in params] for params in ordered)
        adam_states = tuple(adam_state(optimizer) for optimizer in optimizers)
        lrs = tuple(torch.tensor(optimizer.param_groups[0]["lr"], dtype=torch.float64) for optimizer in optimizers)
        group = optimizers[0].param_groups[0]
        if any(o.param_groups[0]["betas"] != group["betas"] or o.param_groups[0]["eps"] != group["eps"]
               for o in optimizers):
            raise ValueError("CompiledUpdateSAC needs the same Adam betas and eps for its three optimisers")
        log_ent_coef = self.log_ent_coef if self.ent_coef_optimizer is not None else None
        fixed = None if log_ent_coef is not None else self.ent_coef_tensor
        action_dim = int(np.prod(self.action_space.shape))
        statistics = []
        for gradient_step_index in range(gradient_steps):
            replay_data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)  # type: ignore[union-attr]
            if replay_data.discounts is not None:
                raise ValueError("CompiledUpdateSAC copies SAC.train without n-step returns")
            noises = (draw_noise(batch_size, action_dim), draw_noise(batch_size, action_dim))
            batch = (replay_data.observations, replay_data.actions, replay_data.next_observations, replay_data.dones,
                     replay_data.rewards)
            settings = (float(self.target_entropy), float(self.gamma), float(self.tau),
                        gradient_step_index % self.target_update_interval == 0)
            statistics.append(step_of(networks, names, tensors, adam_states, log_ent_coef, fixed, lrs, batch,
                                      noises, settings, group["betas"], group["eps"]))
        self._n_updates += gradient_steps
        ent_coef, ent_coef_loss, critic_loss, actor_loss = torch.stack(statistics).numpy().T
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        self.logger.record("train/ent_coef", np.mean(ent_coef.tolist()))
        self.logger.record("train/actor_loss", np.mean(actor_loss.tolist()))
        self.logger.record("train/critic_loss", np.mean(critic_loss.tolist()))
        if log_ent_coef is not None:
            self.logger.record("train/ent_coef_loss", np.mean(ent_coef_loss.tolist()))
