"""What a compiled update is built on (:mod:`optimizers.common.contract.compiled_step`): torch's
single-tensor Adam written out, to the bit, on Adam's own state, and the kernels' and compiler's
choices refused or explained in one line."""

from __future__ import annotations

import pytest
import torch

from optimizers.common import adam_state, adam_step, kernel_options, require_cpp_compiler


def test_adam_step_is_torchs_single_tensor_adam_on_its_own_state():
    torch.manual_seed(0)
    ours, theirs = torch.nn.Linear(5, 3), torch.nn.Linear(5, 3)
    theirs.load_state_dict(ours.state_dict())
    settings = {"lr": 3e-4, "betas": (0.9, 0.999), "eps": 1e-5, "foreach": False}
    optimizer, reference = torch.optim.Adam(ours.parameters(), **settings), torch.optim.Adam(theirs.parameters(), **settings)
    for _ in range(3):
        x = torch.randn(16, 5)
        for module, opt in ((ours, optimizer), (theirs, reference)):
            opt.zero_grad()
            module(x).square().mean().backward()
        parameters = optimizer.param_groups[0]["params"]
        adam_step([p.detach() for p in parameters], [p.grad for p in parameters], *adam_state(optimizer),
                  torch.tensor(3e-4, dtype=torch.float64), (0.9, 0.999), 1e-5)
        reference.step()
    assert all(torch.equal(a, b) for a, b in zip(ours.parameters(), theirs.parameters()))
    assert all(torch.equal(optimizer.state[a][k], reference.state[b][k])
               for a, b in zip(ours.parameters(), theirs.parameters()) for k in ("step", "exp_avg", "exp_avg_sq"))


def test_an_unknown_kernel_choice_or_a_missing_compiler_is_one_line(monkeypatch):
    with pytest.raises(ValueError, match="kernels must be one of 'portable', 'native'; got 'avx512'"):
        kernel_options("avx512")
    assert kernel_options("native") == {}
    monkeypatch.setenv("CXX", "no-such-c++-compiler")
    with pytest.raises(ValueError, match=r"needs a C\+\+ compiler .*apt-get install g\+\+"):
        require_cpp_compiler()
