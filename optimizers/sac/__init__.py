"""SAC (stable-baselines3) on charged environments of the same Problem: the off-policy
reinforcement-learning baseline.

Like PPO, SAC learns a closed-loop policy, an MLP from the 53 observations (59 with
``contact_sensors``; the body's, its spaces taken from the env) to the body's actions (the 20 motors;
40 muscle excitations on the muscle body), trained on the env's own reward, ``distance
progress - energy_weight x energy`` (also when judged on a directed fitness, ``turn_left`` and the like) (``energy_weight``: the problem's, or
:attr:`SACConfig.reward_energy_weight` in its training environments only), and it is judged
like every other optimiser: its current deterministic policy (the actor's squashed mean) is
evaluated by the harness's protocol (the problem's fitness, §2.4) at regular points of the
budget. Unlike PPO it learns off-policy, from a replay buffer of every transition so far, with
an update (by default one gradient step of the two critics, the actor and the entropy
coefficient) after every step: rl-zoo3's update-to-data ratio of 1, which the options
``train_freq`` and ``gradient_steps`` change.

The environments come from the harness (``ctx.make_vec_env``), which charges every step to the
budget; training stops on its own at the last step that fits, so the harness's refusal
(``BudgetSpent``) is only a guard. The best policy so far is kept as plain data only: the
actor's weights (``best_actor.pt``, a tensor state dict), its architecture in ``best.json``
and the observation statistics (``best_normalization.npz``), so that ``load_controller`` (and
``humanoid-crawl replay``) replays it in a fresh process and unpickles nothing.

Every ``checkpoint_seconds`` of the budget the trainer saves its whole state as plain arrays
and tensors (:mod:`optimizers.sac.checkpoint`), the replay buffer included, in the run's
``checkpoint.npz`` (``CHECKPOINT_FORMAT = "plain"``: signed, and read without unpickling, even
with ``--trust-checkpoint``); a killed run resumes from the last one to the very result an
uninterrupted run gives.

Reference: T. Haarnoja et al., "Soft Actor-Critic Algorithms and Applications",
arXiv:1812.05905 (2018), the version with the learned entropy coefficient SB3 implements;
A. Raffin et al., "Stable-Baselines3: Reliable Reinforcement Learning Implementations", JMLR
22(268), 2021; hyperparameters from rl-zoo3 (see :class:`SACConfig`).

The package:

config       SACConfig: every option, rl-zoo3's ``HumanoidBulletEnv-v0`` entry by default
policy       the actor as a controller, and its ``best.json`` loader (kind ``sb3_sac``, :func:`load_sb3_sac`)
buffer       the replay buffer's size and the memory check before it is allocated
checkpoint   the training state as plain data, and back
compiled_update  the update's gradient step compiled (``compile_update``; CompiledUpdateSAC)
bench        what ``humanoid-crawl bench`` times of SAC (:meth:`SACTrainer.bench`)

and here SACTrainer, the plugin (``optimizers.sac:SACTrainer``).
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np
import torch
from stable_baselines3 import SAC
from stable_baselines3.common.logger import HumanOutputFormat, Logger
from stable_baselines3.common.vec_env import VecNormalize

from optimizers.common import (CHECKPOINT_NPZ_LIMIT, BenchPlan, BudgetCallback, EpisodeResult, ObservationNormalizer, Trainer,
                               TrainingContext, check_one_step_fits, normalization_files, require_cpp_compiler,
                               timesteps_left, vector_step_seconds, weights_file)
from . import buffer, checkpoint
from .checkpoint import CHECKPOINT_FILE
from .config import SACConfig
from .policy import KIND, NORMALIZATION_FILE, POLICY_FILE, SACActorController, load_sb3_sac

__all__ = ["SACTrainer", "SACConfig", "SACActorController", "ObservationNormalizer", "LinearLearningRate",
           "load_sb3_sac", "KIND", "POLICY_FILE", "NORMALIZATION_FILE"]


class LinearLearningRate:
    """rl-zoo3's ``linear_schedule(initial_value)``: ``progress_remaining x initial_value``, the
    step size falling from ``initial_value`` at the start to 0 at the end of training (SB3's
    progress runs from 1 to 0 over ``total_timesteps``)."""

    def __init__(self, initial_value: float) -> None:
        self.initial_value = float(initial_value)

    def __call__(self, progress_remaining: float) -> float:
        return progress_remaining * self.initial_value


class SACTrainer(Trainer):
    """stable-baselines3 SAC, MLP actor and twin critics, on ``n_envs`` charged environments.

    One seed gives one result: SB3 is seeded with the run's seed (Python, NumPy and torch
    generators, the action space's and the environments' resets), torch runs on one thread,
    and the environment is deterministic. The curve has one point per evaluation
    (``n_evaluations`` over the budget, plus one at the end); a new best writes
    ``best_actor.pt``, ``best_normalization.npz`` and ``best.json`` into the run folder.
    """

    description = "SAC (stable-baselines3), MLP actor and critics, rl-zoo3's HumanoidBulletEnv-v0 hyperparameters."
    Config = SACConfig
    PRESETS: ClassVar[dict[str, dict[str, Any]]] = {"compiled": {"compile_update": True}}
    """``sac:compiled``: the update's gradient step compiled (:attr:`SACConfig.compile_update`)."""
    CONTROLLER_KINDS: ClassVar[tuple[str, ...]] = (KIND,)
    CHECKPOINT_FORMAT: ClassVar[str] = "plain"
    """Its state is arrays, tensors of numbers and counters: kept as plain data, never a pickle."""
    SMOKE_OPTIONS: ClassVar[dict[str, Any]] = {"net_arch": (32, 32), "batch_size": 32, "learning_starts": 120,
                                               "train_freq": 4, "gradient_steps": 1, "n_evaluations": 2,
                                               "checkpoint_seconds": 10.0}
    """Small networks, the first update after 2 simulated s, one update every 4 steps, two
    evaluations and a checkpoint every 10 s, so a budget of a minute or two trains in seconds."""

    def min_budget_seconds(self) -> float:
        """The random steps before the first update, one step more, and the evaluation of the policy."""
        cfg: SACConfig = self.config
        steps = max(cfg.learning_starts + 1, cfg.train_freq)
        return math.ceil(steps / cfg.n_envs) * cfg.n_envs / self.problem.control_hz + self.problem.evaluation_seconds

    @classmethod
    def bench(cls) -> BenchPlan:
        """SAC's section of ``humanoid-crawl bench`` (:func:`optimizers.sac.bench.plan`): SB3's SAC and
        the compiled update at rl-zoo3's update-to-data ratio, each beside the raw physics."""
        from .bench import plan

        return plan()

    def train(self, ctx: TrainingContext) -> None:
        cfg: SACConfig = self.config
        torch.set_num_threads(1)  # determinism, and no oversubscription of the env processes' cores
        if cfg.compile_update:  # checked here, not in the config: a finished run is reused without compiling
            require_cpp_compiler()
        step_cost = vector_step_seconds(ctx, cfg.n_envs)
        check_one_step_fits(ctx, step_cost)
        saved = ctx.load_checkpoint()
        if saved is not None and not (isinstance(saved, Mapping) and _STATE_KEYS <= set(saved)):
            raise checkpoint.CheckpointMismatch(
                f"checkpoint {ctx.run_dir / CHECKPOINT_FILE} does not hold a state of this SAC run (it lacks "
                f"{sorted(_STATE_KEYS - set(saved)) if isinstance(saved, Mapping) else 'everything'}); delete it "
                f"to restart the run")
        reward = None if cfg.reward_energy_weight is None else {"energy_weight": cfg.reward_energy_weight}
        vec = ctx.make_vec_env(cfg.n_envs, reward)  # charged by the harness; in this process when n_envs is 1
        try:
            # The buffer for every step the whole budget could pay for, at most: the same on resume.
            capacity = buffer.capacity(cfg.buffer_size, math.ceil(ctx.budget.sim_seconds * ctx.problem.control_hz),
                                       cfg.n_envs)
            per_transition = buffer.transition_bytes(vec.observation_space, vec.action_space)
            buffer.check_memory(capacity, per_transition, cfg.buffer_size, buffer.available_memory_bytes())
            buffer.check_checkpoint_size(capacity, per_transition, cfg.buffer_size, CHECKPOINT_NPZ_LIMIT)
            if saved is not None:
                observations = vec.restore_episodes(saved["episodes"])
            env = VecNormalize(vec, norm_obs=True, norm_reward=False, clip_obs=cfg.clip_obs, gamma=cfg.gamma) \
                if cfg.normalize_observations else vec
            vec_normalize = env if cfg.normalize_observations else None
            model = self._new_model(env, capacity)
            if saved is None:
                total_timesteps = timesteps_left(ctx)
            else:
                total_timesteps = int(saved["total_timesteps"])
                checkpoint.restore(saved["sac"], model, vec_normalize, ctx.run_dir / CHECKPOINT_FILE)
                raw = model._last_original_obs if vec_normalize is not None else model._last_obs
                if not np.array_equal(observations, raw):
                    raise RuntimeError("the environments did not replay to their checkpointed state (another "
                                       f"PyBullet build or platform?); delete {CHECKPOINT_FILE} to restart the run")
            model.set_logger(Logger(None, [HumanOutputFormat(sys.stdout)] if cfg.verbose >= 1 else []))
            # a checkpoint at the start of a rollout (after the last update) every checkpoint_seconds, and before the first
            callback = BudgetCallback(ctx, step_cost, ctx.budget.sim_seconds / cfg.n_evaluations, total_timesteps,
                                      evaluate=lambda model: self._evaluate(ctx, model, vec_normalize),
                                      state=lambda callback: self._state(callback, vec_normalize),
                                      checkpoint_interval=cfg.checkpoint_seconds)
            if saved is not None:
                callback.next_evaluation = saved["next_evaluation"]
                callback.next_checkpoint = saved["next_checkpoint"]
                callback.last_evaluated_at = saved["last_evaluated_at"]
            callback.learn(model, resumed=saved is not None)
        finally:
            vec.close()

    def _new_model(self, env: Any, capacity: int) -> SAC:
        cfg: SACConfig = self.config
        learning_rate = LinearLearningRate(cfg.learning_rate) if cfg.linear_learning_rate else cfg.learning_rate
        if cfg.compile_update:
            from .compiled_update import CompiledUpdateSAC

            model_class: type[SAC] = CompiledUpdateSAC
        else:
            model_class = SAC
        return model_class("MlpPolicy", env, learning_rate=learning_rate, buffer_size=capacity,
                   learning_starts=cfg.learning_starts, batch_size=cfg.batch_size, tau=cfg.tau, gamma=cfg.gamma,
                   train_freq=cfg.train_freq, gradient_steps=cfg.gradient_steps, ent_coef=cfg.ent_coef,
                   policy_kwargs={"net_arch": list(cfg.net_arch)}, verbose=cfg.verbose, seed=int(self.seed),
                   device="cpu")

    def _state(self, callback: BudgetCallback, vec_normalize: VecNormalize | None) -> dict[str, Any]:
        """Everything training continues from, at the start of a rollout: plain data
        (:func:`optimizers.sac.checkpoint.capture`), the environments' episodes so far, the counters."""
        return {"sac": checkpoint.capture(callback.model, vec_normalize),
                "episodes": _journals(callback),
                "total_timesteps": callback.total_timesteps, "next_evaluation": callback.next_evaluation,
                "next_checkpoint": callback.next_checkpoint, "last_evaluated_at": callback.last_evaluated_at}

    def _evaluate(self, ctx: TrainingContext, model: SAC, vec_normalize: VecNormalize | None) -> EpisodeResult:
        """Evaluate the current deterministic policy by the harness's protocol; the harness keeps it if best."""
        cfg: SACConfig = self.config
        # normalised with the statistics alone, exactly as the policy replayed from the saved arrays is
        normalization = ObservationNormalizer.of(vec_normalize) if vec_normalize is not None else None
        result = ctx.evaluate(SACActorController(model.actor, normalization))
        ctx.log(result, timesteps=float(model.num_timesteps))
        statistics, fields = normalization_files(normalization, NORMALIZATION_FILE)
        files = {POLICY_FILE: weights_file(model.actor), **statistics}
        manifest: dict[str, Any] = {"policy": POLICY_FILE,
                                    "architecture": {"net_arch": list(cfg.net_arch), "activation": "relu"},
                                    "normalization": None} | fields
        ctx.save_best(kind=KIND, manifest=manifest, result=result, files=files)
        return result


_STATE_KEYS = frozenset({"sac", "episodes", "total_timesteps", "next_evaluation", "next_checkpoint",
                         "last_evaluated_at"})
"""What :meth:`SACTrainer._state` saves, all of which a resumed run needs."""


def _journals(callback: BudgetCallback) -> list[Any]:
    """The charged environments' episodes so far (under VecNormalize, when it is on)."""
    env = callback.model.env
    return (env.venv if isinstance(env, VecNormalize) else env).episode_journals()
