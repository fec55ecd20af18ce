"""PPO (stable-baselines3) on vector environments of the same Problem: the reinforcement-learning baseline.

Unlike the open-loop GA and CMA-ES, PPO learns a closed-loop policy: an MLP from the 53
observations (joint angles and velocities, pelvis state, centre-of-mass height and the
env's 1 Hz phase clock; 59 with ``contact_sensors``, the ground contacts too) to the 20 motor
actions. It is trained on the env's own reward, ``distance progress - energy_weight x energy``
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
"""

from __future__ import annotations

import io
import math
import pickle
import random
import sys
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

import numpy as np
import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.logger import HumanOutputFormat, Logger
from stable_baselines3.common.vec_env import VecNormalize

from optimizers.common import (Controller, EpisodeResult, OptimizerConfig, Trainer, TrainingContext,
                               check_npz, check_torch_archive, exists, is_regular,
                               register_controller_kind)

KIND = "sb3_ppo"
"""``kind`` of a PPO ``best.json``; its loader, :func:`load_sb3_ppo`, is registered for it."""
POLICY_FILE = "best_policy.pt"
"""The policy's weights: a state dict of tensors (``torch.load(weights_only=True)``)."""
NORMALIZATION_FILE = "best_normalization.npz"
"""The observation statistics: arrays ``mean`` and ``var`` (``np.load(allow_pickle=False)``)."""
MODEL_FILE = "best_model.zip"
"""SB3's zip, for ``PPO.load`` (pickles inside: never loaded by the tool)."""
VECNORMALIZE_FILE = "best_vecnormalize.pkl"
"""SB3's pickled ``VecNormalize``, for ``VecNormalize.load`` (never loaded by the tool)."""
ACTIVATIONS = {"tanh": torch.nn.Tanh, "relu": torch.nn.ReLU}


@dataclass
class PPOConfig(OptimizerConfig):
    """Options of :class:`PPOTrainer`.

    The defaults are rl-zoo3's ``HumanoidBulletEnv-v0`` entry in ``hyperparams/ppo.yml``
    (DLR-RM/rl-baselines3-zoo, commit 208b6fdf; the entry is marked "To be tuned" there)::

        normalize: true, n_envs: 8, n_timesteps: 1e7, policy: MlpPolicy, n_steps: 2048,
        batch_size: 64, gae_lambda: 0.95, gamma: 0.99, n_epochs: 10, ent_coef: 0.0,
        learning_rate: 2.5e-4, clip_range: 0.2

    with one change: ``n_timesteps`` is replaced by the run's budget. The 8 environments step
    an equal share a core, the trainer's own process stepping one share (on 2 cores, 4 here and
    4 in one worker: :func:`optimizers.common.runner.vec_env_layout`; each environment's steps
    bit-identical to SB3's ``SubprocVecEnv`` of a process each: :mod:`optimizers.common.vec_env`), so an
    update sees 16,384 steps, 273 simulated s at 60 Hz. (A run's ``run.json`` records the settings
    it ran with; the earlier defaults are in CHANGELOG.md.) ``normalize: true`` is rl-zoo3's
    ``VecNormalize`` with its defaults, observations *and* rewards, with
    the agent's gamma. Fields the entry leaves out are SB3's defaults (vf_coef, max_grad_norm,
    the MLP's 64 x 64 tanh layers).
    """

    n_envs: int = 8
    """Environments stepped in parallel (rl-zoo3: 8): with more than cores, an equal share a
    core, one share in the trainer's process and the rest in worker processes; with at most
    one a core, one worker each; in this process, SB3's DummyVecEnv, when 1."""
    n_steps: int = 2048
    """Steps per environment per rollout (rl-zoo3)."""
    batch_size: int = 64
    """Minibatch size (rl-zoo3)."""
    n_epochs: int = 10
    """Passes over each rollout (rl-zoo3)."""
    learning_rate: float = 2.5e-4
    """Adam step size, constant (rl-zoo3)."""
    gamma: float = 0.99
    """Discount per control step (rl-zoo3); at 60 Hz a horizon of about 1.7 s."""
    gae_lambda: float = 0.95
    """GAE lambda (rl-zoo3)."""
    clip_range: float = 0.2
    """PPO's ratio clip (rl-zoo3)."""
    ent_coef: float = 0.0
    """Entropy bonus (rl-zoo3)."""
    vf_coef: float = 0.5
    """Value-loss weight (SB3 default; rl-zoo3's entry does not set it)."""
    max_grad_norm: float = 0.5
    """Gradient clip (SB3 default; rl-zoo3's entry does not set it)."""
    fused_adam: bool = True
    """Adam's fused CPU kernel (``torch.optim.Adam(fused=True)``) instead of its default loop
    over the parameters: the same update with the same settings (SB3's eps 1e-5), in another
    float order, four times faster a step; a PPO update spends about a third of its time in
    Adam otherwise. One seed still gives one result. False: the loop, as SB3 builds it."""
    compile_update: bool = field(default=False, metadata={"unrecorded_when": False})
    """The update's whole gradient step through ``torch.compile`` (:mod:`optimizers.ppo_update`:
    SB3's ``PPO.train`` loop, copied, each step's loss, gradient, clipping and Adam step one compiled
    function): the same update, in other kernels, so other numbers; one seed still gives one
    result. It takes Adam's step itself, as SB3's Adam loop does, so it needs ``fused_adam=false``
    (the preset ``ppo:compiled`` sets both), and a C++ compiler (``g++``, or ``$CXX``); its kernels:
    ``compile_kernels``. How much faster a simulated second trains: docs/benchmarks.md (``make
    bench`` times it beside the defaults). Off by default, so that every recorded
    PPO run keeps its numbers and its ``run.json`` (which names this option only when it is on),
    and no compiler is needed."""
    compile_kernels: str = field(default="portable", metadata={"unrecorded_when": "portable"})
    """With ``compile_update``, how TorchInductor builds the step's kernels
    (:func:`optimizers.ppo_update.kernel_options`). ``"portable"``: on an x86-64 CPU with AVX2 or
    AVX-512, AVX2 kernels built for ``x86-64-v3``, so that a seed gives the same numbers on
    AVX2 and AVX-512 machines of one vendor, as eager PPO does; TorchInductor's own choice, the
    widest vectors and ``-march=native``, gives another result on each (an AVX-512 AMD EPYC's
    kernels round otherwise than an AVX2 one's). ``"native"``: TorchInductor's own choice, a few per cent faster on
    an AVX-512 machine (the bench's ``native kernels / portable``: docs/benchmarks.md), its numbers
    that kind of CPU's. ``x86-64-v3`` needs g++ 11 or clang 12 or newer."""
    reward_energy_weight: float | None = field(default=None, metadata={"unrecorded_when": None})
    """m per N·m·s: the energy weight of the reward PPO trains on (``distance progress -
    reward_energy_weight x energy``), set in its training environments only
    (``ctx.make_vec_env(reward=...)``, :data:`optimizers.common.problem.REWARD_ENV_KWARGS`). The
    reward is PPO's own surrogate of the fitness, as the GA's mutation rates are the GA's own; the
    problem, its fitness (efficiency = distance / (energy + k) does not depend on it) and every
    evaluation, the final one included, stay the comparison's (docs/fairness.md). None: the
    problem's env's ``energy_weight`` (1e-4 by default), as every PPO run before this option, whose
    ``run.json`` it is left out of at None."""
    net_arch: tuple[int, ...] = (64, 64)
    """Hidden layers of the policy and of the value MLP (SB3's MlpPolicy default, tanh)."""
    normalize_observations: bool = True
    """VecNormalize on observations (rl-zoo3 ``normalize: true``); the statistics are saved with the model."""
    normalize_rewards: bool = True
    """VecNormalize on rewards (rl-zoo3 ``normalize: true``), with discount ``gamma``. Training only:
    evaluation always uses the problem's fitness."""
    clip_obs: float = 10.0
    """Normalised observations are clipped to +-clip_obs (VecNormalize default)."""
    n_evaluations: int = 10
    """The current deterministic policy is evaluated (and logged) after every 1/n_evaluations
    of the budget, and once more when training stops. Each evaluation is one trial of the
    problem, charged to the budget like any other (200 of 30,000 s at ``quick``)."""
    tensorboard_log: str | None = None
    """Folder for SB3's TensorBoard logs (needs the ``tensorboard`` package); None: no logs."""
    verbose: int = 0
    """SB3's verbosity: 0 silent, 1 training statistics on stdout."""

    def __post_init__(self) -> None:
        for name in ("n_envs", "n_steps", "batch_size", "n_epochs", "n_evaluations"):
            value = getattr(self, name)
            if not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be an integer >= 1; got {value!r}")
        if self.reward_energy_weight is not None and not (
                math.isfinite(self.reward_energy_weight) and self.reward_energy_weight >= 0):
            raise ValueError(f"reward_energy_weight must be None or a finite number >= 0; "
                             f"got {self.reward_energy_weight!r}")
        if self.n_steps * self.n_envs < 2:
            raise ValueError("n_steps x n_envs must be > 1 (PPO's advantage normalisation needs two samples)")
        for name in ("learning_rate", "clip_range", "clip_obs"):
            if not (math.isfinite(getattr(self, name)) and getattr(self, name) > 0):
                raise ValueError(f"{name} must be > 0; got {getattr(self, name)!r}")
        for name in ("gamma", "gae_lambda"):
            if not 0 < getattr(self, name) <= 1:
                raise ValueError(f"{name} must be in (0, 1]; got {getattr(self, name)!r}")
        self.net_arch = tuple(int(n) for n in self.net_arch)
        from optimizers.ppo_update import KERNELS

        if self.compile_kernels not in KERNELS:
            raise ValueError(f"compile_kernels must be one of {', '.join(map(repr, KERNELS))}; "
                             f"got {self.compile_kernels!r}")
        if self.compile_kernels != "portable" and not self.compile_update:
            raise ValueError(f"compile_kernels={self.compile_kernels!r} builds compile_update's kernels: "
                             "set compile_update=true too, or leave compile_kernels at 'portable'")
        if self.compile_update and self.fused_adam:
            raise ValueError("compile_update=true takes Adam's step itself, as SB3's Adam loop does, not fused: "
                             "set fused_adam=false too (the preset ppo:compiled sets both)")


class ObservationNormalizer:
    """``VecNormalize.normalize_obs`` from its statistics alone, operation for operation (so a
    replayed policy sees the very inputs it was evaluated on): clip((obs - mean) /
    sqrt(var + epsilon), -clip_obs, clip_obs), as float32."""

    def __init__(self, mean: np.ndarray, var: np.ndarray, epsilon: float, clip_obs: float) -> None:
        self.mean, self.var = np.asarray(mean, dtype=np.float64), np.asarray(var, dtype=np.float64)
        self.epsilon, self.clip_obs = float(epsilon), float(clip_obs)

    @classmethod
    def of(cls, vec_normalize: VecNormalize) -> ObservationNormalizer:
        rms = vec_normalize.obs_rms
        return cls(rms.mean.copy(), rms.var.copy(), vec_normalize.epsilon, vec_normalize.clip_obs)

    def normalize_obs(self, obs: np.ndarray) -> np.ndarray:
        return np.clip((obs - self.mean) / np.sqrt(self.var + self.epsilon), -self.clip_obs,
                       self.clip_obs).astype(np.float32)


class SB3PolicyController(Controller):
    """A trained SB3 policy as a controller: normalise the observation with the saved
    statistics, return the policy's deterministic action (the mean of its Gaussian, clipped
    to [-1, 1]). Closed-loop: the time argument is not used (the observation carries the
    env's phase clock)."""

    def __init__(self, policy: Any, normalization: Any | None) -> None:
        self.policy = policy
        self.normalization = normalization

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Arriving in a pool worker (sent in memory by the evaluator, never read from a file):
        run on one torch thread there, as training does, so that two workers on two cores do
        not each start a thread per core beside their physics."""
        self.__dict__.update(state)
        torch.set_num_threads(1)

    def act(self, observation: np.ndarray, time: float) -> np.ndarray:
        obs = np.asarray(observation, dtype=np.float32)
        if self.normalization is not None:
            obs = self.normalization.normalize_obs(obs)
        action, _ = self.policy.predict(obs, deterministic=True)
        return action


def _plain_file(path: Path, doc: Mapping[str, Any], key: str) -> Path:
    """The file ``doc[key]`` names: a plain file name in the folder of ``path``, nothing else."""
    name = doc.get(key)
    if not isinstance(name, str) or not name or Path(name).name != name or name in (".", ".."):
        raise ValueError(f"{path}: {key!r} must be a plain file name in the folder of best.json; got {name!r}")
    file = Path(path).parent / name
    if not exists(file):
        raise ValueError(f"{path}: the policy file {name} is missing beside it")
    if not is_regular(file):
        raise ValueError(f"{path}: the policy file {name} is not a regular file (a link, a FIFO or a device); only "
                         f"a file beside best.json is read")
    return file


def load_sb3_ppo(path: Path, doc: Mapping[str, Any]) -> SB3PolicyController:
    """The loader of kind ``sb3_ppo``: the policy from plain data, unpickling nothing: the
    architecture from ``best.json``, the weights through ``torch.load(weights_only=True)``,
    the observation statistics through ``np.load(allow_pickle=False)``. File names must be
    plain names beside ``best.json``."""
    from stable_baselines3.common.policies import ActorCriticPolicy

    from optimizers.common import Problem

    if "policy" not in doc:
        raise ValueError(f"{path}: this PPO best.json names only SB3's pickled files (an older version of the "
                         f"tool); they are not loaded: rerun, or use PPO.load yourself if you made them")
    architecture = doc.get("architecture")
    if not isinstance(architecture, Mapping) or architecture.get("activation") not in ACTIVATIONS \
            or not isinstance(architecture.get("net_arch"), list) \
            or not all(isinstance(n, int) and not isinstance(n, bool) and 0 < n <= 1024 for n in architecture["net_arch"]) \
            or len(architecture["net_arch"]) > 8:
        raise ValueError(f"{path}: 'architecture' must be {{'net_arch': [up to 8 layer widths of 1..1024], "
                         f"'activation': one of {sorted(ACTIVATIONS)}}}; got {architecture!r}")
    for key in ("epsilon", "clip_obs") if doc.get("normalization") is not None else ():
        value = doc.get(key)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value) and value > 0):
            raise ValueError(f"{path}: {key!r} must be a finite number > 0; got {value!r}")
    weights = _plain_file(path, doc, "policy")
    normalization_file = _plain_file(path, doc, "normalization") if doc.get("normalization") is not None else None
    problem = Problem.from_dict(doc["problem"])
    env = problem.make_env()
    spaces = env.observation_space, env.action_space
    env.close()
    try:
        net = list(architecture["net_arch"])
        # ortho_init=False: the weights are loaded next, so no time or global random numbers go to initialising them
        policy = ActorCriticPolicy(*spaces, lr_schedule=lambda _: 0.0, net_arch={"pi": net, "vf": net},
                                   activation_fn=ACTIVATIONS[architecture["activation"]], ortho_init=False)
        own = policy.state_dict()
        # sizes from the archive's headers first: a file that would allocate more than the policy holds is refused
        checked = check_torch_archive(weights, sum(t.numel() * t.element_size() for t in own.values()))
        with warnings.catch_warnings():  # torch warns about foreign pickle protocols before refusing them
            warnings.simplefilter("ignore")
            state = torch.load(io.BytesIO(checked), map_location="cpu", weights_only=True)  # tensors only
        if not isinstance(state, Mapping) or set(state) != set(own) or any(
                not isinstance(state[k], torch.Tensor) or state[k].shape != own[k].shape for k in own):
            raise ValueError(f"the weights are not of this architecture's tensors ({len(own)} of their shapes)")
        policy.load_state_dict(state)  # strict: every tensor of the architecture, of its shape
        normalization = None
        if normalization_file is not None:
            shape = spaces[0].shape
            data = check_npz(normalization_file, {"mean": (shape, ("<f8", "<f4")), "var": (shape, ("<f8", "<f4"))})
            with np.load(io.BytesIO(data), allow_pickle=False) as stats:
                normalization = ObservationNormalizer(stats["mean"], stats["var"], float(doc["epsilon"]),
                                                      float(doc["clip_obs"]))
            if normalization.mean.shape != spaces[0].shape or normalization.var.shape != spaces[0].shape:
                raise ValueError(f"statistics of shape {normalization.mean.shape}, observations {spaces[0].shape}")
    except Exception as e:  # a corrupt, foreign or crafted file: one clear line, nothing run
        raise ValueError(f"{path}: cannot load the PPO policy ({type(e).__name__}: {' '.join(str(e).split())})") from None
    policy.set_training_mode(False)
    return SB3PolicyController(policy, normalization)


register_controller_kind(KIND, load_sb3_ppo, files=("policy", "normalization"))


def _get_generators() -> dict[str, Any]:
    """The global generators SB3 draws from: minibatch order (NumPy), action sampling (torch)."""
    return {"python": random.getstate(), "numpy": np.random.get_state(), "torch": torch.get_rng_state()}


def _set_generators(state: Mapping[str, Any]) -> None:
    random.setstate(state["python"])
    np.random.set_state(state["numpy"])
    torch.set_rng_state(state["torch"])


def _fits(ctx: TrainingContext, step_cost: float) -> bool:
    """Whether one more vector step, and then the evaluation of the policy training ends with
    (charged like any evaluation: ``problem.evaluation_seconds``, K trials), keep the charged simulated seconds
    within the budget.

    Exact, with no tolerance: stricter than the harness's own check, so the harness never has
    to refuse a step (``BudgetSpent``), and the run never charges more than its budget."""
    return ctx.sim_seconds_used + step_cost + ctx.problem.evaluation_seconds <= ctx.budget.sim_seconds


class _BudgetCallback(BaseCallback):
    """Stops training after the last step that fits in the budget, evaluates the policy at
    every ``interval`` simulated seconds of it, and saves a checkpoint before every rollout
    (so after every update)."""

    def __init__(self, trainer: PPOTrainer, ctx: TrainingContext, vec_normalize: VecNormalize,
                 step_cost: float, interval: float, total_timesteps: int) -> None:
        super().__init__()
        self.trainer, self.ctx, self.vec_normalize = trainer, ctx, vec_normalize
        self.step_cost, self.interval, self.total_timesteps = step_cost, interval, total_timesteps
        self.next_evaluation = interval
        self.last_evaluated_at: float | None = None

    def _on_rollout_start(self) -> None:
        self.ctx.save_checkpoint(self.trainer._state(self))

    def _on_step(self) -> bool:
        used = self.ctx.sim_seconds_used
        if used + 1e-9 >= self.next_evaluation:
            self.evaluate()
            while self.next_evaluation <= used + 1e-9:
                self.next_evaluation += self.interval
        return _fits(self.ctx, self.step_cost)  # False ends model.learn before the next step

    def evaluate(self) -> None:
        self.trainer._evaluate(self.ctx, self.model, self.vec_normalize)
        self.last_evaluated_at = self.ctx.sim_seconds_used  # after the evaluation's own charge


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
    :class:`~optimizers.common.charging.EpisodeJournal`). A killed run resumes from it to the very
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

    def train(self, ctx: TrainingContext) -> None:
        cfg: PPOConfig = self.config
        torch.set_num_threads(1)  # determinism, and no oversubscription of the env processes' cores
        if cfg.compile_update:  # checked here, not in the config: a finished run is reused without compiling
            from optimizers.ppo_update import cpp_compiler

            if cpp_compiler() is None:
                raise ValueError("compile_update=true needs a C++ compiler for torch.compile (g++, or the one $CXX "
                                 "names), and none is installed: install one (Debian: apt-get install g++) or "
                                 "leave compile_update false")
        # Simulated s of one vector step, computed as the harness charges it (n_envs x one control step).
        step_cost = cfg.n_envs * (1.0 / ctx.problem.control_hz)
        if not _fits(ctx, step_cost):
            raise ValueError(f"budget {ctx.budget.sim_seconds:g} sim s leaves no room for one step and the "
                             f"evaluation of its policy ({step_cost + ctx.problem.evaluation_seconds:g} sim s)")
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
                # At least every step the budget has left (so learn never ends early); the callback stops it.
                total_timesteps = math.ceil(ctx.sim_seconds_left * ctx.problem.control_hz)
            else:
                vec_normalize, model, total_timesteps = self._restore(saved, vec)
            if cfg.tensorboard_log is None:  # SB3's own logger would make an empty temporary folder
                model.set_logger(Logger(None, [HumanOutputFormat(sys.stdout)] if cfg.verbose >= 1 else []))
            callback = _BudgetCallback(self, ctx, vec_normalize, step_cost,
                                       ctx.budget.sim_seconds / cfg.n_evaluations, total_timesteps)
            if saved is not None:
                callback.next_evaluation = saved["next_evaluation"]
                callback.last_evaluated_at = saved["last_evaluated_at"]
                _set_generators(saved["generators"])  # last: loading the model reseeds them
            model.learn(total_timesteps=total_timesteps - model.num_timesteps, callback=callback,
                        reset_num_timesteps=saved is None, progress_bar=False)
            if callback.last_evaluated_at != ctx.sim_seconds_used:
                callback.evaluate()  # the policy training ended with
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
            from optimizers.ppo_update import CompiledUpdatePPO, NativeKernelsPPO

            return NativeKernelsPPO if self.config.compile_kernels == "native" else CompiledUpdatePPO
        return PPO

    def _state(self, callback: _BudgetCallback) -> dict[str, Any]:
        """Everything training continues from, at the start of a rollout."""
        buffer = io.BytesIO()
        callback.model.save(buffer)
        return {"model": buffer.getvalue(),
                "vecnormalize": pickle.dumps(callback.vec_normalize, protocol=pickle.HIGHEST_PROTOCOL),
                "returns": callback.vec_normalize.returns.copy(),  # VecNormalize's pickle leaves them out
                "episodes": callback.vec_normalize.venv.episode_journals(),  # the ChargedVecEnv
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
        weights, zipped = io.BytesIO(), io.BytesIO()
        torch.save(model.policy.state_dict(), weights)
        model.save(zipped)
        files = {POLICY_FILE: weights.getvalue(), MODEL_FILE: zipped.getvalue()}
        manifest: dict[str, Any] = {
            "policy": POLICY_FILE, "architecture": {"net_arch": list(cfg.net_arch), "activation": "tanh"},
            "normalization": None, "sb3_model": MODEL_FILE, "sb3_vecnormalize": None}
        if normalization is not None:
            stats = io.BytesIO()
            np.savez(stats, mean=normalization.mean, var=normalization.var)
            files[NORMALIZATION_FILE] = stats.getvalue()
            files[VECNORMALIZE_FILE] = pickle.dumps(vec_normalize, protocol=pickle.HIGHEST_PROTOCOL)
            manifest |= {"normalization": NORMALIZATION_FILE, "epsilon": normalization.epsilon,
                         "clip_obs": normalization.clip_obs, "sb3_vecnormalize": VECNORMALIZE_FILE}
        ctx.save_best(kind=KIND, manifest=manifest, result=result, files=files)
        return result
