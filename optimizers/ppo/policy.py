"""A trained PPO policy as a controller, and the loader of its ``best.json`` (kind ``sb3_ppo``).

A PPO best is kept as plain data: the policy's weights (a tensor state dict read back with
``torch.load(weights_only=True)``, which loads tensors and nothing else), its architecture in
``best.json``, and the ``VecNormalize`` statistics as arrays (read with ``allow_pickle=False``), so
that ``load_controller("best.json")`` replays it like any controller and unpickles nothing.
"""

from __future__ import annotations

import io
import math
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch

from optimizers.common import (Controller, ObservationNormalizer, check_npz, check_torch_archive, exists,
                               is_regular, register_controller_kind)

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

