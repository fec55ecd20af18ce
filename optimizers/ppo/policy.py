"""A trained PPO policy as a controller, and the loader of its ``best.json`` (kind ``sb3_ppo``).

A PPO best is kept as plain data: the policy's weights (a tensor state dict read back with
``torch.load(weights_only=True)``, which loads tensors and nothing else), its architecture in
``best.json``, and the ``VecNormalize`` statistics as arrays (read with ``allow_pickle=False``), so
that ``load_controller("best.json")`` replays it like any controller and unpickles nothing.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import torch

from optimizers.common import PolicyController, load_policy, register_controller_kind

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


class SB3PolicyController(PolicyController):
    """A trained PPO policy as a controller (:class:`optimizers.common.PolicyController`): normalise
    the observation with the saved statistics, return the policy's deterministic action (the mean
    of its Gaussian, clipped to [-1, 1]). Closed-loop: the time argument is not used (the
    observation carries the env's phase clock)."""


def load_sb3_ppo(path: Path, doc: Mapping[str, Any]) -> SB3PolicyController:
    """The loader of kind ``sb3_ppo``: the policy from plain data, unpickling nothing: the
    architecture from ``best.json``, the weights through ``torch.load(weights_only=True)``,
    the observation statistics through ``np.load(allow_pickle=False)``
    (:func:`optimizers.common.load_policy`). File names must be plain names beside ``best.json``."""
    from stable_baselines3.common.policies import ActorCriticPolicy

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

    def build(observation_space: Any, action_space: Any) -> ActorCriticPolicy:
        net = list(architecture["net_arch"])
        # ortho_init=False: the weights are loaded next, so no time or global random numbers go to initialising them
        return ActorCriticPolicy(observation_space, action_space, lr_schedule=lambda _: 0.0,
                                 net_arch={"pi": net, "vf": net}, activation_fn=ACTIVATIONS[architecture["activation"]],
                                 ortho_init=False)

    policy, normalization = load_policy(path, doc, build, "PPO")
    policy.set_training_mode(False)
    return SB3PolicyController(policy, normalization)


register_controller_kind(KIND, load_sb3_ppo, files=("policy", "normalization"))

