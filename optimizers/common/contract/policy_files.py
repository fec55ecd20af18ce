"""A trained policy's plain files beside its ``best.json``: written by a reinforcement-learning
trainer, read back by its controller kind's loader, unpickling nothing.

The weights are a tensor state dict (``torch.save``), read back with
``torch.load(weights_only=True)``, which loads tensors and nothing else, once the archive's
headers declare no more than the policy holds (:func:`~optimizers.common.storage.run_files.check_torch_archive`);
the observation statistics are the arrays ``mean`` and ``var`` of an ``.npz``
(``np.savez``), read back with ``allow_pickle=False`` once their headers are checked
(:func:`~optimizers.common.storage.run_files.check_npz`), and ``epsilon`` and ``clip_obs`` are numbers
in ``best.json``. The architecture, which only the plugin knows how to build, is the
plugin's: :func:`load_policy` takes a function that builds the (untrained) network.

PPO's (kind ``sb3_ppo``) and SAC's (kind ``sb3_sac``) best policies are kept in these files; a
file name a ``best.json`` holds must be a plain name in its own folder (:func:`file_beside`),
as ``optimizers/common/storage/run_files.py`` reads every file of a folder a user may have been sent.
"""

from __future__ import annotations

import io
import math
import pickle
import warnings
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch
from gymnasium import spaces

from ..storage.run_files import check_npz, check_torch_archive, exists, is_regular
from .observation_normalizer import ObservationNormalizer
from .problem import Problem

NORMALIZATION_FILE = "best_normalization.npz"
"""The observation statistics' file name: arrays ``mean`` and ``var`` (``np.load(allow_pickle=False)``)."""

STATISTICS_DTYPES = ("<f8", "<f4")
"""The dtypes the statistics' arrays may have: float64 (``VecNormalize``'s own, what
:func:`normalization_files` writes) or float32."""


def file_beside(path: Path, doc: Mapping[str, Any], key: str) -> Path:
    """The file ``doc[key]`` names: a plain file name in the folder of ``path`` (the
    ``best.json``), a regular file there, nothing else; else a ValueError in one line."""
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


def weights_file(module: torch.nn.Module) -> bytes:
    """The bytes of ``module``'s weights as :func:`load_policy` reads them: its state dict,
    ``torch.save``'d."""
    weights = io.BytesIO()
    torch.save(module.state_dict(), weights)
    return weights.getvalue()


def normalization_files(normalization: ObservationNormalizer | None,
                        name: str = NORMALIZATION_FILE) -> tuple[dict[str, bytes], dict[str, Any]]:
    """The files and the ``best.json`` fields of the observation statistics a policy was
    evaluated with: ``({name: npz bytes}, {"normalization": name, "epsilon": ..., "clip_obs": ...})``,
    or, for a policy trained on raw observations, ``({}, {"normalization": None})``. Merge the
    fields into the manifest with ``|`` (its key ``normalization`` keeps its place)."""
    if normalization is None:
        return {}, {"normalization": None}
    stats = io.BytesIO()
    np.savez(stats, mean=normalization.mean, var=normalization.var)
    return ({name: stats.getvalue()},
            {"normalization": name, "epsilon": normalization.epsilon, "clip_obs": normalization.clip_obs})


def _check_normalization_fields(path: Path, doc: Mapping[str, Any]) -> None:
    for key in ("epsilon", "clip_obs") if doc.get("normalization") is not None else ():
        value = doc.get(key)
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value) and value > 0):
            raise ValueError(f"{path}: {key!r} must be a finite number > 0; got {value!r}")


def _load_weights(module: torch.nn.Module, file: Path) -> None:
    """``module``'s weights from ``file``, strictly: every tensor of the architecture, of its shape."""
    own = module.state_dict()
    # sizes from the archive's headers first: a file that would allocate more than the policy holds is refused
    checked = check_torch_archive(file, sum(t.numel() * t.element_size() for t in own.values()))
    try:
        with warnings.catch_warnings():  # torch warns about foreign pickle protocols before refusing them
            warnings.simplefilter("ignore")
            state = torch.load(io.BytesIO(checked), map_location="cpu", weights_only=True)  # tensors only
    except pickle.UnpicklingError:  # torch's own message advises weights_only=False: not to a user sent the file
        raise ValueError(f"{file.name} holds objects other than tensors and numbers, which are not loaded "
                         f"(unpickling them could run code)") from None
    if not isinstance(state, Mapping) or set(state) != set(own) or any(
            not isinstance(state[k], torch.Tensor) or state[k].shape != own[k].shape for k in own):
        raise ValueError(f"the weights are not of this architecture's tensors ({len(own)} of their shapes)")
    module.load_state_dict(state)


def _load_normalization(file: Path, doc: Mapping[str, Any], shape: tuple[int, ...]) -> ObservationNormalizer:
    data = check_npz(file, {"mean": (shape, STATISTICS_DTYPES), "var": (shape, STATISTICS_DTYPES)})
    with np.load(io.BytesIO(data), allow_pickle=False) as stats:
        normalization = ObservationNormalizer(stats["mean"], stats["var"], float(doc["epsilon"]),
                                              float(doc["clip_obs"]))
    if normalization.mean.shape != shape or normalization.var.shape != shape:
        raise ValueError(f"statistics of shape {normalization.mean.shape}, observations {shape}")
    return normalization


def load_policy(path: Path, doc: Mapping[str, Any], build: Callable[[spaces.Space, spaces.Space], torch.nn.Module],
                what: str) -> tuple[torch.nn.Module, ObservationNormalizer | None]:
    """A trained policy and its observation statistics from the plain files ``best.json`` names,
    for a controller kind's loader, unpickling nothing.

    ``path``, ``doc``: the ``best.json`` and its document, whose ``policy`` names the weights
    (:func:`weights_file`) and ``normalization`` the statistics (:func:`normalization_files`), or
    None. ``build(observation_space, action_space)``: the untrained network of the architecture
    the plugin read from ``doc`` (check it first), for the spaces of ``doc["problem"]``'s env;
    its weights are then loaded strictly. ``what``: the policy's name in messages (``"PPO"``).
    Bad fields and missing or non-regular files are a ValueError naming them; a corrupt, foreign or
    crafted file is one ValueError line, ``{path}: cannot load the {what} policy (...)``."""
    _check_normalization_fields(path, doc)
    weights = file_beside(path, doc, "policy")
    normalization_file = file_beside(path, doc, "normalization") if doc.get("normalization") is not None else None
    env = Problem.from_dict(doc["problem"]).make_env()
    observation_space, action_space = env.observation_space, env.action_space
    env.close()
    try:
        module = build(observation_space, action_space)
        _load_weights(module, weights)
        normalization = None
        if normalization_file is not None:
            normalization = _load_normalization(normalization_file, doc, observation_space.shape)
    except Exception as e:  # a corrupt, foreign or crafted file: one clear line, nothing run
        raise ValueError(f"{path}: cannot load the {what} policy ({type(e).__name__}: {' '.join(str(e).split())})") from None
    return module, normalization
