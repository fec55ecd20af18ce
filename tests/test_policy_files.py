"""A trained policy's plain files (:mod:`optimizers.common.contract.policy_files`), which PPO's and
SAC's bests are kept in: written and read back to the same tensors and statistics, a crafted or
misplaced file refused in one line, and ``import optimizers`` still free of torch."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
import torch

from optimizers.common import (ObservationNormalizer, Problem, file_beside, load_policy, normalization_files,
                               weights_file)

PROBLEM = Problem()


def _build(observation_space, action_space) -> torch.nn.Module:
    return torch.nn.Linear(observation_space.shape[0], action_space.shape[0])


def _best(tmp_path, module: torch.nn.Module, normalization: ObservationNormalizer | None, **fields):
    statistics, manifest = normalization_files(normalization)
    (tmp_path / "weights.pt").write_bytes(weights_file(module))
    for name, data in statistics.items():
        (tmp_path / name).write_bytes(data)
    doc = {"problem": PROBLEM.to_dict(), "policy": "weights.pt", **manifest, **fields}
    (tmp_path / "best.json").write_text(json.dumps(doc))
    return tmp_path / "best.json", doc


def test_a_policy_and_its_statistics_read_back_as_they_were_written(tmp_path):
    env = PROBLEM.make_env()
    torch.manual_seed(0)
    module = _build(env.observation_space, env.action_space)
    shape = env.observation_space.shape
    env.close()
    rng = np.random.default_rng(0)
    normalization = ObservationNormalizer(rng.normal(size=shape), rng.uniform(0.5, 2, size=shape), 1e-8, 10.0)
    path, doc = _best(tmp_path, module, normalization)
    assert doc["normalization"] == "best_normalization.npz" and (doc["epsilon"], doc["clip_obs"]) == (1e-8, 10.0)
    loaded, stats = load_policy(path, doc, _build, "test")
    assert all(torch.equal(a, b) for a, b in zip(loaded.state_dict().values(), module.state_dict().values()))
    assert np.array_equal(stats.mean, normalization.mean) and np.array_equal(stats.var, normalization.var)
    path, doc = _best(tmp_path, module, None)
    assert load_policy(path, doc, _build, "test")[1] is None and doc["normalization"] is None


def test_a_bad_field_a_misplaced_file_or_foreign_weights_are_one_line(tmp_path):
    env = PROBLEM.make_env()
    module = _build(env.observation_space, env.action_space)
    env.close()
    normalization = ObservationNormalizer(np.zeros(53), np.ones(53), 1e-8, 10.0)
    path, doc = _best(tmp_path, module, normalization)
    with pytest.raises(ValueError, match="'clip_obs' must be a finite number > 0; got nan"):
        load_policy(path, {**doc, "clip_obs": float("nan")}, _build, "test")
    with pytest.raises(ValueError, match="'policy' must be a plain file name in the folder of best.json"):
        file_beside(path, {**doc, "policy": str(tmp_path / "weights.pt")}, "policy")
    (tmp_path / "link.pt").symlink_to(tmp_path / "weights.pt")
    with pytest.raises(ValueError, match="link.pt is not a regular file"):
        file_beside(path, {**doc, "policy": "link.pt"}, "policy")
    other = torch.nn.Linear(3, 2)
    with pytest.raises(ValueError, match=r"cannot load the test policy \(ValueError: the weights are not of this"):
        load_policy(path, doc, lambda *spaces: other, "test")


def test_importing_the_framework_imports_no_torch_until_a_policy_name_is_used():
    code = ("import sys, optimizers, optimizers.common\n"
            "print('torch' in sys.modules)\n"
            "from optimizers.common import load_policy\n"
            "print('torch' in sys.modules, optimizers.load_policy is load_policy)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "True", "True"]
