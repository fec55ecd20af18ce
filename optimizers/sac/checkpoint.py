"""SAC's training state as plain data: arrays (``.npz``, read with ``allow_pickle=False``), tensors
(``torch.save`` of tensors and numbers, read with ``torch.load(weights_only=True)``) and JSON
numbers, and back, so that a resumed run continues exactly where the saved one was.

What a state holds, at the start of a rollout (after the last update):

* the replay buffer's filled rows (observations, next observations, actions, rewards, done and
  timeout flags), its write position and whether it has wrapped;
* the actor, both critics and their targets; the three Adam optimisers' states (actor, critics,
  entropy coefficient) and the log entropy coefficient;
* the observation statistics (``VecNormalize``'s running mean, variance and count, and its
  return statistics), the last observation, normalised and raw;
* the generators SB3 draws from: Python's and NumPy's global ones (the buffer's sampling),
  torch's (the policy's action noise) and the action space's (the random actions before
  ``learning_starts``);
* SB3's counters (``num_timesteps``, updates, episodes).

Nothing here unpickles: a state that is not of this format, or whose arrays or tensors are not
of the shapes this run's model holds, is refused in one line (:class:`CheckpointMismatch`).
"""

from __future__ import annotations

import io
import random
import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import torch
from stable_baselines3 import SAC
from stable_baselines3.common.vec_env import VecNormalize

from optimizers.common import CHECKPOINT_FILES, check_npz, check_torch_archive

CHECKPOINT_FILE = CHECKPOINT_FILES["plain"]
"""The run folder's checkpoint of a SAC run (the harness writes it: SAC's format is plain)."""
FORMAT = "humanoid-crawl sac state 1"
"""The ``format`` of a state this module writes; a state of another is refused."""
BUFFER_ARRAYS = ("observations", "next_observations", "actions", "rewards", "dones", "timeouts")
"""SB3 ``ReplayBuffer`` arrays a state holds (their filled rows)."""


class CheckpointMismatch(ValueError):
    """A saved state that is not of this format or of this run's model."""


def _optimizers(model: SAC) -> dict[str, torch.optim.Optimizer]:
    optimizers = {"actor_optimizer": model.actor.optimizer, "critic_optimizer": model.critic.optimizer}
    if model.ent_coef_optimizer is not None:
        optimizers["ent_coef_optimizer"] = model.ent_coef_optimizer
    return optimizers


def capture(model: SAC, vec_normalize: VecNormalize | None) -> dict[str, Any]:
    """The state of ``model`` (and its observation normalisation) now, as plain data:
    ``{"format", "arrays": npz bytes, "tensors": torch.save bytes, "numbers": JSON numbers}``."""
    buffer = model.replay_buffer
    rows = buffer.buffer_size if buffer.full else buffer.pos
    arrays: dict[str, np.ndarray] = {f"buffer_{name}": getattr(buffer, name)[:rows] for name in BUFFER_ARRAYS}
    arrays["last_obs"] = model._last_obs
    python = random.getstate()
    arrays["rng_python"] = np.asarray(python[1], dtype=np.int64)
    numpy_state = np.random.get_state()
    arrays["rng_numpy"] = np.asarray(numpy_state[1], dtype=np.uint32)
    arrays["rng_torch"] = torch.get_rng_state().numpy()
    numbers: dict[str, Any] = {
        "num_timesteps": model.num_timesteps, "n_updates": model._n_updates, "episode_num": model._episode_num,
        "buffer_rows": rows, "buffer_pos": buffer.pos, "buffer_full": bool(buffer.full),
        "rng_python_version": python[0], "rng_python_gauss": python[2],
        "rng_numpy_pos": int(numpy_state[2]), "rng_numpy_has_gauss": int(numpy_state[3]),
        "rng_numpy_gauss": float(numpy_state[4]),
        "rng_action_space": _pcg64_numbers(model.action_space.np_random.bit_generator.state),
    }
    if vec_normalize is not None:
        arrays |= {"last_original_obs": model._last_original_obs, "obs_mean": vec_normalize.obs_rms.mean,
                   "obs_var": vec_normalize.obs_rms.var, "ret_mean": vec_normalize.ret_rms.mean,
                   "ret_var": vec_normalize.ret_rms.var, "returns": vec_normalize.returns}
        numbers |= {"obs_count": float(vec_normalize.obs_rms.count), "ret_count": float(vec_normalize.ret_rms.count)}
    stream = io.BytesIO()
    np.savez(stream, **arrays)
    tensors: dict[str, Any] = {"policy": model.policy.state_dict()}
    tensors |= {name: optimizer.state_dict() for name, optimizer in _optimizers(model).items()}
    if model.ent_coef_optimizer is not None:
        tensors["log_ent_coef"] = model.log_ent_coef.detach().clone()
    weights = io.BytesIO()
    torch.save(tensors, weights)
    return {"format": FORMAT, "arrays": stream.getvalue(), "tensors": weights.getvalue(), "numbers": numbers}


def _pcg64_numbers(state: Mapping[str, Any]) -> dict[str, Any]:
    if state.get("bit_generator") != "PCG64":
        raise TypeError(f"the action space draws from {state.get('bit_generator')}, not PCG64")
    return {"state": str(state["state"]["state"]), "inc": str(state["state"]["inc"]),
            "has_uint32": int(state["has_uint32"]), "uinteger": int(state["uinteger"])}


def _expected_arrays(model: SAC, vec_normalize: VecNormalize | None,
                     rows: int) -> dict[str, tuple[tuple[int, ...], tuple[str, ...]]]:
    """Every array of a state of ``model`` with ``rows`` buffer rows: {name: (shape, dtypes)}."""
    buffer = model.replay_buffer
    expected = {f"buffer_{name}": ((rows, *getattr(buffer, name).shape[1:]), (getattr(buffer, name).dtype.str,))
                for name in BUFFER_ARRAYS}
    n_envs, obs_shape = model.n_envs, model.observation_space.shape
    expected |= {"last_obs": ((n_envs, *obs_shape), ("<f4", "<f8")), "rng_python": ((625,), ("<i8",)),
                 "rng_numpy": ((624,), ("<u4",)), "rng_torch": (tuple(torch.get_rng_state().shape), ("|u1",))}
    if vec_normalize is not None:
        expected |= {"last_original_obs": ((n_envs, *obs_shape), ("<f4", "<f8")),
                     "obs_mean": (obs_shape, ("<f8",)), "obs_var": (obs_shape, ("<f8",)),
                     "ret_mean": ((), ("<f8",)), "ret_var": ((), ("<f8",)), "returns": ((n_envs,), ("<f8",))}
    return expected


def _number(numbers: Mapping[str, Any], key: str, kind: type | tuple[type, ...]) -> Any:
    value = numbers.get(key)
    if isinstance(value, bool) and kind is not bool or not isinstance(value, kind):
        raise CheckpointMismatch(f"its number {key!r} is {value!r}")
    return value


def restore(saved: Mapping[str, Any], model: SAC, vec_normalize: VecNormalize | None, where: Path) -> None:
    """Put the state ``saved`` (of :func:`capture`) into ``model``, freshly built with this run's
    options, and ``vec_normalize``; ``where`` names the checkpoint in messages. Raises
    :class:`CheckpointMismatch` (one line) for a state not of this format or of this model."""
    try:
        _restore(saved, model, vec_normalize, where)
    except CheckpointMismatch as e:
        raise CheckpointMismatch(f"checkpoint {where} does not hold a state of this SAC run ({e}); delete it to "
                                 f"restart the run") from None
    except Exception as e:  # a state this code did not write: one line, nothing run
        raise CheckpointMismatch(f"checkpoint {where} does not hold a state of this SAC run ({type(e).__name__}: "
                                 f"{' '.join(str(e).split())}); delete it to restart the run") from None


def _restore(saved: Mapping[str, Any], model: SAC, vec_normalize: VecNormalize | None, where: Path) -> None:
    if not isinstance(saved, Mapping) or saved.get("format") != FORMAT:
        found = saved.get("format") if isinstance(saved, Mapping) else type(saved).__name__
        raise CheckpointMismatch(f"its format is {found!r}, not {FORMAT!r}")
    numbers = saved.get("numbers")
    if not isinstance(numbers, Mapping) or not isinstance(saved.get("arrays"), bytes) \
            or not isinstance(saved.get("tensors"), bytes):
        raise CheckpointMismatch("it lacks its arrays, tensors or numbers")
    buffer = model.replay_buffer
    rows = _number(numbers, "buffer_rows", int)
    pos, full = _number(numbers, "buffer_pos", int), _number(numbers, "buffer_full", bool)
    if not (0 <= pos < buffer.buffer_size and rows == (buffer.buffer_size if full else pos)):
        raise CheckpointMismatch(f"its buffer of {rows} rows at {pos} (full: {full}) is not one of "
                                 f"{buffer.buffer_size} rows")
    # the arrays' headers checked before a byte of them is allocated
    data = check_npz(where, _expected_arrays(model, vec_normalize, rows), data=saved["arrays"])
    with np.load(io.BytesIO(data), allow_pickle=False) as stored:
        arrays = {name: stored[name] for name in stored.files}
    own = _own_tensors(model)
    weights = check_torch_archive(where, 4 * sum(t.numel() * t.element_size() for t in own["policy"].values()),
                                  data=saved["tensors"])
    with warnings.catch_warnings():  # torch warns about foreign pickle protocols before refusing them
        warnings.simplefilter("ignore")
        tensors = torch.load(io.BytesIO(weights), map_location="cpu", weights_only=True)  # tensors, numbers only
    if not isinstance(tensors, Mapping) or set(tensors) != set(own):
        raise CheckpointMismatch(f"its tensors are {sorted(tensors) if isinstance(tensors, Mapping) else tensors!r}, "
                                 f"not {sorted(own)}")
    policy = tensors["policy"]
    if not isinstance(policy, Mapping) or set(policy) != set(own["policy"]) or any(
            not isinstance(policy[k], torch.Tensor) or policy[k].shape != v.shape for k, v in own["policy"].items()):
        raise CheckpointMismatch("its networks are not of this run's architecture")
    for name, optimizer in _optimizers(model).items():
        _check_adam_state(name, tensors[name], optimizer)

    # everything checked: now change the model
    model.policy.load_state_dict(policy)
    for name, optimizer in _optimizers(model).items():
        optimizer.load_state_dict(tensors[name])
    if model.ent_coef_optimizer is not None:
        with torch.no_grad():
            model.log_ent_coef.copy_(tensors["log_ent_coef"])  # in place: the optimiser holds this tensor
    for name in BUFFER_ARRAYS:
        getattr(buffer, name)[:rows] = arrays[f"buffer_{name}"]
    buffer.pos, buffer.full = pos, full
    model._last_obs = arrays["last_obs"]
    model.num_timesteps = _number(numbers, "num_timesteps", int)
    model._n_updates = _number(numbers, "n_updates", int)
    model._episode_num = _number(numbers, "episode_num", int)
    if vec_normalize is not None:
        model._last_original_obs = arrays["last_original_obs"]
        vec_normalize.obs_rms.mean, vec_normalize.obs_rms.var = arrays["obs_mean"], arrays["obs_var"]
        vec_normalize.obs_rms.count = _number(numbers, "obs_count", float)
        vec_normalize.ret_rms.mean, vec_normalize.ret_rms.var = arrays["ret_mean"], arrays["ret_var"]
        vec_normalize.ret_rms.count = _number(numbers, "ret_count", float)
        vec_normalize.returns = arrays["returns"]
    set_generators(arrays, numbers, model)


def set_generators(arrays: Mapping[str, np.ndarray], numbers: Mapping[str, Any], model: SAC) -> None:
    """The generators SB3 draws from, as :func:`capture` saw them (call it last: building a model
    reseeds them)."""
    gauss = numbers.get("rng_python_gauss")
    if gauss is not None and not isinstance(gauss, float):
        raise CheckpointMismatch(f"its number 'rng_python_gauss' is {gauss!r}")
    random.setstate((_number(numbers, "rng_python_version", int), tuple(int(v) for v in arrays["rng_python"]), gauss))
    np.random.set_state(("MT19937", arrays["rng_numpy"], _number(numbers, "rng_numpy_pos", int),
                         _number(numbers, "rng_numpy_has_gauss", int), _number(numbers, "rng_numpy_gauss", float)))
    torch.set_rng_state(torch.from_numpy(arrays["rng_torch"].copy()))
    pcg = numbers.get("rng_action_space")
    if not isinstance(pcg, Mapping):
        raise CheckpointMismatch(f"its number 'rng_action_space' is {pcg!r}")
    model.action_space.np_random.bit_generator.state = {
        "bit_generator": "PCG64", "state": {"state": int(_number(pcg, "state", str)), "inc": int(_number(pcg, "inc", str))},
        "has_uint32": _number(pcg, "has_uint32", int), "uinteger": _number(pcg, "uinteger", int)}


def _own_tensors(model: SAC) -> dict[str, Any]:
    own: dict[str, Any] = {"policy": model.policy.state_dict()}
    own |= {name: None for name in _optimizers(model)}
    if model.ent_coef_optimizer is not None:
        own["log_ent_coef"] = model.log_ent_coef
    return own


def _check_adam_state(name: str, state: Any, optimizer: torch.optim.Optimizer) -> None:
    """That ``state`` is an Adam state dict of ``optimizer``'s parameters, moment for moment of
    their shapes (``load_state_dict`` checks the groups' sizes, not the moments')."""
    params = [p for group in optimizer.param_groups for p in group["params"]]
    if not isinstance(state, Mapping) or not isinstance(state.get("state"), Mapping) \
            or not isinstance(state.get("param_groups"), list):
        raise CheckpointMismatch(f"its {name} is not an optimiser's state")
    for index, moments in state["state"].items():
        if not isinstance(index, int) or not 0 <= index < len(params) or not isinstance(moments, Mapping) or any(
                not isinstance(moments.get(k), torch.Tensor) or moments[k].shape != params[index].shape
                for k in ("exp_avg", "exp_avg_sq")):
            raise CheckpointMismatch(f"its {name} holds moments not of this run's parameters")
