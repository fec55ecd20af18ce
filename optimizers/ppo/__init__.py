"""PPO (stable-baselines3) on vector environments of the same Problem: the reinforcement-learning baseline.

Unlike the open-loop GA and CMA-ES, PPO learns a closed-loop policy: an MLP from the 53
observations (joint angles and velocities, pelvis state, centre-of-mass height and the
env's 1 Hz phase clock; 59 with ``contact_sensors``, the ground contacts too; the spaces are the
env's) to the body's actions (the 20 motors; 40 muscle excitations on the muscle body). It is
trained on the env's own reward, ``distance progress - energy_weight x energy``, also when judged
on a directed fitness (``turn_left`` and the like)
(``energy_weight``: the problem's, or :attr:`PPOConfig.reward_energy_weight` in its training
environments only; the energy-penalised reward, see :class:`humanoid_crawl_env.HumanoidCrawlEnv`; it has no
injury term, also under the fitness ``safe_efficiency``), and judged like every other optimiser: its
current deterministic policy is evaluated by the harness's protocol (the problem's
fitness, §2.4) at regular points of the budget, which gives it a curve on the same axes.

The environments come from the harness (``ctx.make_vec_env``), which charges every step
to the budget and refuses (with ``BudgetSpent``) a step the budget cannot pay for;
training stops on its own before that, at the last step that fits, so the refusal is only
a guard. The best policy so far is kept as plain data: its weights
(``best_policy.pt``, a tensor state dict read back with ``torch.load(weights_only=True)``, which
loads tensors and nothing else), its architecture in ``best.json``, and the ``VecNormalize``
statistics as arrays (``best_normalization.npz``, read with ``allow_pickle=False``), so that
``load_controller("best.json")`` (and ``humanoid-crawl replay``) replays it like any controller
and unpickles nothing.

.. warning:: SB3's own files are kept beside them for ``PPO.load`` users: ``best_model.zip``
   and ``best_vecnormalize.pkl`` hold **pickled Python objects**, and unpickling can run
   arbitrary code. The tool never loads them; load them yourself only if you made them.

Reference: J. Schulman et al., "Proximal Policy Optimization Algorithms", arXiv:1707.06347
(2017); A. Raffin et al., "Stable-Baselines3: Reliable Reinforcement Learning
Implementations", JMLR 22(268), 2021; hyperparameters from rl-zoo3 (see :class:`PPOConfig`).

The package:

config            PPOConfig: every option, rl-zoo3's ``HumanoidBulletEnv-v0`` entry by default
policy            a trained policy as a controller (SB3PolicyController), and its ``best.json``
                  loader (kind ``sb3_ppo``, :func:`load_sb3_ppo`)
compiled_update   the update's gradient step compiled (``compile_update``; CompiledUpdatePPO)
bench             what ``humanoid-crawl bench`` times of PPO (:meth:`PPOTrainer.bench`)

and here PPOTrainer, the plugin (``optimizers.ppo:PPOTrainer``, the class path that runs,
``best.json`` files and checkpoints record). ``optimizers.ppo_update`` is the former name of
:mod:`optimizers.ppo.compiled_update`, the very module.
"""

from __future__ import annotations

import io
import pickle
import random
import sys
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.logger import HumanOutputFormat, Logger
from stable_baselines3.common.vec_env import VecNormalize

from optimizers.common import (BenchPlan, BudgetCallback, EpisodeResult, ObservationNormalizer, Trainer,
                               TrainingContext, check_one_step_fits, normalization_files, require_cpp_compiler,
                               timesteps_left, vector_step_seconds, weights_file)

from .config import PPOConfig
from .policy import (ACTIVATIONS, KIND, MODEL_FILE, NORMALIZATION_FILE, POLICY_FILE, VECNORMALIZE_FILE,
                     SB3PolicyController, load_sb3_ppo)

__all__ = ["PPOTrainer", "PPOConfig", "SB3PolicyController", "ObservationNormalizer", "load_sb3_ppo", "KIND",
           "POLICY_FILE", "NORMALIZATION_FILE", "MODEL_FILE", "VECNORMALIZE_FILE", "ACTIVATIONS"]


def _get_generators() -> dict[str, Any]:
    """The global generators SB3 draws from: minibatch order (NumPy), action sampling (torch)."""
    return {"python": random.getstate(), "numpy": np.random.get_state(), "torch": torch.get_rng_state()}


def _set_generators(state: Mapping[str, Any]) -> None:
    random.setstate(state["python"])
    np.random.set_state(state["numpy"])
    torch.set_rng_state(state["torch"])


class PPOTrainer(Trainer):
    """stable-baselines3 PPO, MLP policy, on ``n_envs`` charged environments of the problem.

    One seed gives one result: SB3 is seeded with the run's seed (Python, NumPy and torch
    generators, and the environments' resets), torch runs on one thread, and the environment
    is deterministic. The curve has one point per evaluation (``n_evaluations`` over the
    budget, plus one at the end); a new best writes ``best_model.zip``,
    ``best_vecnormalize.pkl`` and ``best.json`` into the run folder.

    Before every rollout (so after every update, and once before the first) it saves a
    checkpoint: the model with its Adam state (SB3's zip), the ``VecNormalize`` statistics
    and running returns, the Python, NumPy and torch generators, and each environment's
    episode so far (replayed on resume, and checked against the saved last observation; see
    :class:`~optimizers.common.contract.charging.EpisodeJournal`). A killed run resumes from it to the very
    result an uninterrupted run gives. (SB3's own iteration count restarts, so its verbose
    and TensorBoard logs of a resumed run number iterations from the resume.)
    """

    description = "PPO (stable-baselines3), MLP policy, rl-zoo3's HumanoidBulletEnv-v0 hyperparameters."
    Config = PPOConfig
    PRESETS: ClassVar[dict[str, dict[str, Any]]] = {"compiled": {"compile_update": True, "fused_adam": False}}
    """``ppo:compiled``: the update's gradient step compiled (:attr:`PPOConfig.compile_update`)."""
    CONTROLLER_KINDS: ClassVar[tuple[str, ...]] = (KIND,)
    SMOKE_OPTIONS: ClassVar[dict[str, Any]] = {"n_envs": 2, "n_steps": 32, "batch_size": 32, "n_epochs": 2,
                                               "n_evaluations": 2}
    """An update every 64 steps (about 1 simulated s) and two evaluations, so a budget of a
    minute or two trains (every evaluation is charged: 20 s on the paper's problem)."""

    def min_budget_seconds(self) -> float:
        """One rollout of ``n_envs x n_steps`` steps and the evaluation of the policy it trains."""
        cfg: PPOConfig = self.config
        return cfg.n_envs * cfg.n_steps / self.problem.control_hz + self.problem.evaluation_seconds

    @classmethod
    def bench(cls) -> BenchPlan:
        """PPO's section of ``humanoid-crawl bench`` (:func:`optimizers.ppo.bench.plan`): six settings,
        from PPO's first defaults to the compiled update, and a timer of ``model.learn`` and its updates."""
        from .bench import plan

        return plan()

    def train(self, ctx: TrainingContext) -> None:
        cfg: PPOConfig = self.config
        torch.set_num_threads(1)  # determinism, and no oversubscription of the env processes' cores
        if cfg.compile_update:  # checked here, not in the config: a finished run is reused without compiling
            require_cpp_compiler()
        step_cost = vector_step_seconds(ctx, cfg.n_envs)
        check_one_step_fits(ctx, step_cost)
        if cfg.tensorboard_log is not None:
            try:
                from torch.utils.tensorboard import SummaryWriter  # noqa: F401
            except ImportError:
                raise ImportError("tensorboard_log needs the tensorboard package (pip install tensorboard)") from None
        saved = ctx.load_checkpoint()
        reward = None if cfg.reward_energy_weight is None else {"energy_weight": cfg.reward_energy_weight}
        vec = ctx.make_vec_env(cfg.n_envs, reward)  # charged by the harness; worker processes unless n_envs is 1
        try:
            if saved is None:
                vec_normalize = VecNormalize(vec, norm_obs=cfg.normalize_observations,
                                             norm_reward=cfg.normalize_rewards, clip_obs=cfg.clip_obs,
                                             gamma=cfg.gamma)
                model = self._new_model(vec_normalize)
                total_timesteps = timesteps_left(ctx)
            else:
                vec_normalize, model, total_timesteps = self._restore(saved, vec)
            if cfg.tensorboard_log is None:  # SB3's own logger would make an empty temporary folder
                model.set_logger(Logger(None, [HumanOutputFormat(sys.stdout)] if cfg.verbose >= 1 else []))
            # a checkpoint before every rollout, so after every update
            callback = BudgetCallback(ctx, step_cost, ctx.budget.sim_seconds / cfg.n_evaluations, total_timesteps,
                                      evaluate=lambda model: self._evaluate(ctx, model, vec_normalize),
                                      state=lambda callback: self._state(callback, vec_normalize))
            if saved is not None:
                callback.next_evaluation = saved["next_evaluation"]
                callback.last_evaluated_at = saved["last_evaluated_at"]
                _set_generators(saved["generators"])  # last: loading the model reseeds them
            callback.learn(model, resumed=saved is not None)
        finally:
            vec.close()

    def _new_model(self, vec_normalize: VecNormalize) -> PPO:
        cfg: PPOConfig = self.config
        return self._model_class()(
            "MlpPolicy", vec_normalize, learning_rate=cfg.learning_rate, n_steps=cfg.n_steps,
            batch_size=cfg.batch_size, n_epochs=cfg.n_epochs, gamma=cfg.gamma,
            gae_lambda=cfg.gae_lambda, clip_range=cfg.clip_range, ent_coef=cfg.ent_coef,
            vf_coef=cfg.vf_coef, max_grad_norm=cfg.max_grad_norm,
            policy_kwargs={"net_arch": {"pi": list(cfg.net_arch), "vf": list(cfg.net_arch)},
                           # SB3's own Adam eps, which it sets only when no optimizer_kwargs are given
                           "optimizer_kwargs": {"eps": 1e-5, **({"fused": True} if cfg.fused_adam else {})}},
            tensorboard_log=cfg.tensorboard_log, verbose=cfg.verbose, seed=int(self.seed), device="cpu",
        )

    def _model_class(self) -> type[PPO]:
        if self.config.compile_update:
            from .compiled_update import CompiledUpdatePPO, NativeKernelsPPO

            return NativeKernelsPPO if self.config.compile_kernels == "native" else CompiledUpdatePPO
        return PPO

    def _state(self, callback: BudgetCallback, vec_normalize: VecNormalize) -> dict[str, Any]:
        """Everything training continues from, at the start of a rollout."""
        buffer = io.BytesIO()
        callback.model.save(buffer)
        return {"model": buffer.getvalue(),
                "vecnormalize": pickle.dumps(vec_normalize, protocol=pickle.HIGHEST_PROTOCOL),
                "returns": vec_normalize.returns.copy(),  # VecNormalize's pickle leaves them out
                "episodes": vec_normalize.venv.episode_journals(),  # the ChargedVecEnv
                "generators": _get_generators(),
                "total_timesteps": callback.total_timesteps,
                "next_evaluation": callback.next_evaluation,
                "last_evaluated_at": callback.last_evaluated_at}

    def _restore(self, saved: Mapping[str, Any], vec: Any) -> tuple[VecNormalize, PPO, int]:
        observations = vec.restore_episodes(saved["episodes"])
        vec_normalize: VecNormalize = pickle.loads(saved["vecnormalize"])  # noqa: S301 (our own checkpoint)
        if not np.array_equal(observations, vec_normalize.old_obs):
            raise RuntimeError("the environments did not replay to their checkpointed state (another PyBullet "
                               "build or platform?); delete checkpoint.pkl to restart the run")
        vec_normalize.set_venv(vec)
        vec_normalize.returns = saved["returns"].copy()
        # force_reset=False keeps the saved last observation: the environments are mid-episode.
        # (PPO.load also queues reset seeds in the VecEnv; unused, since training never resets it.)
        model = self._model_class().load(io.BytesIO(saved["model"]), env=vec_normalize, device="cpu", force_reset=False)
        return vec_normalize, model, saved["total_timesteps"]

    def _evaluate(self, ctx: TrainingContext, model: PPO, vec_normalize: VecNormalize) -> EpisodeResult:
        """Evaluate the current deterministic policy by the harness's protocol; the harness keeps it if best."""
        # The controller evaluated here normalises with the statistics alone, exactly as the one
        # replayed from the saved arrays does.
        cfg: PPOConfig = self.config
        normalization = ObservationNormalizer.of(vec_normalize) if cfg.normalize_observations else None
        controller = SB3PolicyController(model.policy, normalization)
        result = ctx.evaluate(controller)
        ctx.log(result, timesteps=float(model.num_timesteps))
        weights, zipped = weights_file(model.policy), io.BytesIO()
        model.save(zipped)
        statistics, fields = normalization_files(normalization, NORMALIZATION_FILE)
        files = {POLICY_FILE: weights, MODEL_FILE: zipped.getvalue(), **statistics}
        manifest: dict[str, Any] = {
            "policy": POLICY_FILE, "architecture": {"net_arch": list(cfg.net_arch), "activation": "tanh"},
            "normalization": None, "sb3_model": MODEL_FILE, "sb3_vecnormalize": None} | fields
        if normalization is not None:
            files[VECNORMALIZE_FILE] = pickle.dumps(vec_normalize, protocol=pickle.HIGHEST_PROTOCOL)
            manifest["sb3_vecnormalize"] = VECNORMALIZE_FILE
        ctx.save_best(kind=KIND, manifest=manifest, result=result, files=files)
        return result
