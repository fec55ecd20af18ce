"""Several environments per worker process: a stable-baselines3 VecEnv for more environments than cores.

SB3's ``SubprocVecEnv`` gives every environment a process of its own. rl-zoo3 trains PPO on the
humanoid with 8 environments, and on a 2-core machine 8 processes contend for 2 cores while
the main process waits for the slowest. :class:`GroupedSubprocVecEnv` steps the same
environments in ``processes`` workers, each stepping its share one after the other with SB3's
own per-environment rule (auto-reset, ``terminal_observation``, ``TimeLimit.truncated``), and
stacks the results as ``SubprocVecEnv`` does. Every environment sees the same calls in the same
order either way, so the observations, rewards (float64, as ``SubprocVecEnv`` gives them; SB3's
``DummyVecEnv`` gives float32) and infos are bit-identical to ``SubprocVecEnv``'s (tested).
"""

from __future__ import annotations

import multiprocessing as mp
import warnings
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import CloudpickleWrapper, VecEnv, VecEnvIndices
from stable_baselines3.common.vec_env.patch_gym import _patch_env
from stable_baselines3.common.vec_env.subproc_vec_env import _stack_obs


def _step(env: gym.Env, action: Any, reset_info: dict[str, Any]) -> tuple:
    """One environment's step as SB3's ``SubprocVecEnv`` worker takes it (stable-baselines3
    2.x, ``subproc_vec_env._worker``): a finished episode resets at once, and its last
    observation goes into the info. ``reset_info`` is the environment's last reset's, which
    SB3's worker sends with every step."""
    observation, reward, terminated, truncated, info = env.step(action)
    done = terminated or truncated
    info["TimeLimit.truncated"] = truncated and not terminated
    if done:
        info["terminal_observation"] = observation
        observation, reset_info = env.reset()
    return observation, reward, done, info, reset_info


def _worker(remote: Any, parent_remote: Any, env_fns: CloudpickleWrapper) -> None:
    from stable_baselines3.common.env_util import is_wrapped

    parent_remote.close()
    envs = [_patch_env(fn()) for fn in env_fns.var]
    reset_infos: list[dict[str, Any]] = [{} for _ in envs]
    while True:
        try:
            cmd, data = remote.recv()
            if cmd == "step":
                out = [_step(env, action, info) for env, action, info in zip(envs, data, reset_infos, strict=True)]
                reset_infos = [step[4] for step in out]
                remote.send(out)
            elif cmd == "reset":
                out = []
                for env, (seed, options) in zip(envs, data, strict=True):
                    out.append(env.reset(seed=seed, **({"options": options} if options else {})))
                reset_infos = [info for _, info in out]
                remote.send(out)
            elif cmd == "env_method":
                indices, name, args, kwargs = data
                remote.send([envs[i].get_wrapper_attr(name)(*args, **kwargs) for i in indices])
            elif cmd == "get_attr":
                indices, name = data
                remote.send([envs[i].get_wrapper_attr(name) for i in indices])
            elif cmd == "set_attr":
                indices, name, value = data
                remote.send([setattr(envs[i], name, value) for i in indices])
            elif cmd == "has_attr":
                try:
                    for env in envs:
                        env.get_wrapper_attr(data)
                    remote.send(True)
                except AttributeError:
                    remote.send(False)
            elif cmd == "is_wrapped":
                indices, wrapper = data
                remote.send([is_wrapped(envs[i], wrapper) for i in indices])
            elif cmd == "render":
                (indices,) = data
                remote.send([envs[i].render() for i in indices])
            elif cmd == "get_spaces":
                remote.send((envs[0].observation_space, envs[0].action_space))
            elif cmd == "close":
                for env in envs:
                    env.close()
                remote.close()
                break
            else:
                raise NotImplementedError(f"`{cmd}` is not implemented in the worker")
        except (EOFError, KeyboardInterrupt):
            break


def split(n_envs: int, processes: int) -> list[list[int]]:
    """Environment indices per process: consecutive, the first ``n_envs % processes`` one longer."""
    if isinstance(processes, bool) or not isinstance(processes, int) or not 1 <= processes <= n_envs:
        raise ValueError(f"processes must be an integer in 1..n_envs ({n_envs}); got {processes!r}")
    size, extra = divmod(n_envs, processes)
    groups, start = [], 0
    for k in range(processes):
        end = start + size + (k < extra)
        groups.append(list(range(start, end)))
        start = end
    return groups


class GroupedSubprocVecEnv(VecEnv):
    """``SubprocVecEnv``'s environments, ``len(env_fns) / processes`` to a worker process."""

    def __init__(self, env_fns: Sequence[Callable[[], gym.Env]], processes: int, start_method: str | None = None):
        self.groups = split(len(env_fns), processes)
        self.where = [(g, i) for g, group in enumerate(self.groups) for i in range(len(group))]
        """Global env index -> (process, index within it)."""
        ctx = mp.get_context(start_method or ("forkserver" if "forkserver" in mp.get_all_start_methods() else "spawn"))
        self.remotes, work_remotes = zip(*[ctx.Pipe() for _ in self.groups], strict=True)
        self.processes = []
        for work_remote, remote, group in zip(work_remotes, self.remotes, self.groups, strict=True):
            fns = CloudpickleWrapper([env_fns[i] for i in group])
            process = ctx.Process(target=_worker, args=(work_remote, remote, fns), daemon=True)
            process.start()
            self.processes.append(process)
            work_remote.close()
        self.waiting = self.closed = False
        self.remotes[0].send(("get_spaces", None))
        observation_space, action_space = self.remotes[0].recv()
        super().__init__(len(env_fns), observation_space, action_space)

    def step_async(self, actions: np.ndarray) -> None:
        for remote, group in zip(self.remotes, self.groups, strict=True):
            remote.send(("step", [actions[i] for i in group]))
        self.waiting = True

    def step_wait(self) -> Any:
        results = [r for remote in self.remotes for r in remote.recv()]
        self.waiting = False
        obs, rews, dones, infos, self.reset_infos = zip(*results, strict=True)
        return _stack_obs(obs, self.observation_space), np.stack(rews), np.stack(dones), infos

    def reset(self) -> Any:
        for remote, group in zip(self.remotes, self.groups, strict=True):
            remote.send(("reset", [(self._seeds[i], self._options[i]) for i in group]))
        results = [r for remote in self.remotes for r in remote.recv()]
        obs, self.reset_infos = zip(*results, strict=True)
        self._reset_seeds()
        self._reset_options()
        return _stack_obs(obs, self.observation_space)

    def close(self) -> None:
        if self.closed:
            return
        if self.waiting:
            for remote in self.remotes:
                remote.recv()
        for remote in self.remotes:
            remote.send(("close", None))
        for process in self.processes:
            process.join()
        for remote in self.remotes:
            remote.close()
        self.closed = True

    def _ask(self, cmd: str, indices: VecEnvIndices, *data: Any) -> list[Any]:
        """Send ``cmd`` to the processes holding ``indices``; their answers in the order of ``indices``."""
        wanted = list(self._get_indices(indices))
        per_process: dict[int, list[int]] = {}
        for i in wanted:
            g, local = self.where[i]
            per_process.setdefault(g, []).append(local)
        for g, local in per_process.items():
            self.remotes[g].send((cmd, (local, *data)))
        answers = {g: iter(self.remotes[g].recv()) for g in per_process}
        return [next(answers[self.where[i][0]]) for i in wanted]

    def env_method(self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **method_kwargs: Any) -> list[Any]:
        return self._ask("env_method", indices, method_name, method_args, method_kwargs)

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return self._ask("get_attr", indices, attr_name)

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        self._ask("set_attr", indices, attr_name, value)

    def has_attr(self, attr_name: str) -> bool:
        for remote in self.remotes:
            remote.send(("has_attr", attr_name))
        return all([remote.recv() for remote in self.remotes])

    def env_is_wrapped(self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None) -> list[bool]:
        return self._ask("is_wrapped", indices, wrapper_class)

    def get_images(self) -> Sequence[np.ndarray | None]:
        if self.render_mode != "rgb_array":
            warnings.warn(f"The render mode is {self.render_mode}, but this method assumes it is `rgb_array` "
                          "to obtain images.")
            return [None] * self.num_envs
        return self._ask("render", None)
