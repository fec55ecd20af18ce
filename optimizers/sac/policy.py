"""A trained SAC actor as a controller, and the loader of its ``best.json`` (kind ``sb3_sac``).

A SAC best is kept as plain data only: the actor's weights (a tensor state dict read back with
``torch.load(weights_only=True)``, which loads tensors and nothing else), its architecture in
``best.json``, and the ``VecNormalize`` observation statistics as arrays (read with
``allow_pickle=False``). Unlike PPO, no SB3 zip or pickle is written beside them at all. The
critics are not kept: the deterministic action is the actor's alone.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import torch
from gymnasium import spaces
from stable_baselines3.common.torch_layers import FlattenExtractor
from stable_baselines3.sac.policies import Actor

from optimizers.common import ObservationNormalizer, PolicyController, load_policy, register_controller_kind

KIND = "sb3_sac"
"""``kind`` of a SAC ``best.json``; its loader, :func:`load_sb3_sac`, is registered for it."""
POLICY_FILE = "best_actor.pt"
"""The actor's weights: a state dict of tensors (``torch.load(weights_only=True)``)."""
NORMALIZATION_FILE = "best_normalization.npz"
"""The observation statistics: arrays ``mean`` and ``var`` (``np.load(allow_pickle=False)``)."""
ACTIVATIONS = {"relu": torch.nn.ReLU, "tanh": torch.nn.Tanh}


class SACActorController(PolicyController):
    """A trained SAC actor as a controller (:class:`optimizers.common.PolicyController`): normalise
    the observation with the saved statistics, return the actor's deterministic action (the
    tanh-squashed mean of its Gaussian, in the action space's [-1, 1]). Closed-loop: the time
    argument is not used (the observation carries the env's phase clock)."""

    def __init__(self, actor: Actor, normalization: ObservationNormalizer | None) -> None:
        super().__init__(actor, normalization)

    @property
    def actor(self) -> Actor:
        """The actor (:attr:`policy`)."""
        return self.policy


def make_actor(observation_space: spaces.Box, action_space: spaces.Box, net_arch: list[int],
               activation: str) -> Actor:
    """SB3's SAC actor as ``SACPolicy`` builds it (its own flatten extractor, no gSDE), its
    initial weights drawn without touching the global torch generator (they are loaded next)."""
    with torch.random.fork_rng(devices=[]):
        extractor = FlattenExtractor(observation_space)
        actor = Actor(observation_space, action_space, net_arch=list(net_arch), features_extractor=extractor,
                      features_dim=extractor.features_dim, activation_fn=ACTIVATIONS[activation])
    actor.set_training_mode(False)
    return actor


def load_sb3_sac(path: Path, doc: Mapping[str, Any]) -> SACActorController:
    """The loader of kind ``sb3_sac``: the actor from plain data, unpickling nothing: the
    architecture from ``best.json``, the weights through ``torch.load(weights_only=True)``, the
    observation statistics through ``np.load(allow_pickle=False)``, each file's size and
    headers checked before it is read (:func:`optimizers.common.load_policy`). File names must be plain
    names beside ``best.json``."""
    architecture = doc.get("architecture")
    if not isinstance(architecture, Mapping) or architecture.get("activation") not in ACTIVATIONS \
            or not isinstance(architecture.get("net_arch"), list) or not 1 <= len(architecture["net_arch"]) <= 8 \
            or not all(isinstance(n, int) and not isinstance(n, bool) and 0 < n <= 1024 for n in architecture["net_arch"]):
        raise ValueError(f"{path}: 'architecture' must be {{'net_arch': [1 to 8 layer widths of 1..1024], "
                         f"'activation': one of {sorted(ACTIVATIONS)}}}; got {architecture!r}")

    def build(observation_space: spaces.Box, action_space: spaces.Box) -> Actor:
        return make_actor(observation_space, action_space, architecture["net_arch"], architecture["activation"])

    actor, normalization = load_policy(path, doc, build, "SAC")
    return SACActorController(actor, normalization)


register_controller_kind(KIND, load_sb3_sac, files=("policy", "normalization"))
