"""What a trainer needs to compile its update's gradient step with ``torch.compile``: the C++
compiler TorchInductor calls, the kernels it builds, torch's Adam step written out so that it
compiles into the same graph, and the compiling itself, one copy a model.

PPO's and SAC's compiled updates (``compile_update``) are built on it:
``optimizers.ppo.compiled_update`` says why each choice was made and what it measured
(docs/benchmarks.md). The formulas are torch 2.13.0's; only how they are computed changes.
"""

from __future__ import annotations

import os
import platform
import shutil
import types
from collections.abc import Callable, Sequence
from typing import Any

import torch
from torch.distributions import Distribution
from torch.optim.optimizer import _get_scalar_dtype

PORTABLE_KERNELS = {"cpp.simdlen": 256, "cpp.march": "x86-64-v3"}
"""TorchInductor's code generation for a compiled step on an x86-64 CPU with AVX2 or AVX-512: AVX2
vectors (256 bits), built for ``x86-64-v3`` (AVX2, FMA), not TorchInductor's own choice of the
widest vectors the CPU has and ``-march=native``. Kernels built for AVX-512 sum in other orders and
round otherwise: on an AVX-512 AMD EPYC, a seed's compiled PPO run and the same run with AVX2
kernels ended at other weights, and these kernels gave the very numbers TorchInductor's own AVX2
kernels give there (``ATEN_CPU_CAPABILITY=avx2`` and a fresh TorchInductor cache).
With these options both kinds of machine build the same kernels from the same source; what else
the step calls is PyTorch's own (the matrix products), which gives eager PPO one result on AMD's AVX2
and AVX-512 machines alike (docs/comparing.md). So a run stopped on one should resume on
the other to the same numbers (not yet run across two machines). What it costs on an AVX-512 machine:
docs/benchmarks.md."""

KERNELS = ("portable", "native")
"""The ways :func:`kernel_options` builds the kernels: ``"portable"`` (:data:`PORTABLE_KERNELS`) or
``"native"`` (TorchInductor's own choice)."""


def cpp_compiler() -> str | None:
    """The C++ compiler TorchInductor would call (``$CXX``, else ``g++``), if it is installed."""
    return shutil.which(os.environ.get("CXX") or "g++")


def require_cpp_compiler() -> None:
    """A ValueError in one line, saying what to install, unless :func:`cpp_compiler` finds one.
    A trainer checks it when it trains, not in its config: a finished run is reused without
    compiling."""
    if cpp_compiler() is None:
        raise ValueError("compile_update=true needs a C++ compiler for torch.compile (g++, or the one $CXX "
                         "names), and none is installed: install one (Debian: apt-get install g++) or "
                         "leave compile_update false")


def kernel_options(kernels: str = "portable") -> dict[str, Any]:
    """TorchInductor's options for a compiled step's kernels. ``"portable"``:
    :data:`PORTABLE_KERNELS` on an x86-64 CPU with AVX2 or AVX-512, and elsewhere (another
    architecture, an x86-64 CPU without AVX2) TorchInductor's own choice, whose numbers are then
    that kind of CPU's. ``"native"``: TorchInductor's own choice everywhere (the widest vectors,
    ``-march=native``)."""
    if kernels not in KERNELS:
        raise ValueError(f"kernels must be one of {', '.join(map(repr, KERNELS))}; got {kernels!r}")
    if (kernels == "portable" and platform.machine().lower() in ("x86_64", "amd64")
            and torch.backends.cpu.get_cpu_capability() in ("AVX2", "AVX512")):
        return dict(PORTABLE_KERNELS)
    return {}


def compile_step(function: Callable[..., torch.Tensor], kernels: str = "portable") -> Callable[..., torch.Tensor]:
    """``function`` (a gradient step) through ``torch.compile``, for one model, as one graph, its
    kernels as :func:`kernel_options` builds them for ``kernels`` (one of :data:`KERNELS`).

    ``fullgraph=True``: a step that could not be traced whole fails, instead of running its
    gradient eagerly between compiled pieces. ``dynamic=False``: each input shape gets its own
    kernels. Each call compiles a copy of ``function`` with its own code object.
    Dynamo keeps its compiled versions per code object, up to ``recompile_limit`` (8); one model
    needs one version a minibatch shape, while a process that trains many models (a sweep, a
    comparison's runs one after another) would pass the limit with one shared function (an error
    with ``fullgraph``, eager numbers without it). With a copy each, no run depends on what the
    process compiled before. (TorchInductor's disk cache still spares the compiling itself when
    the same graph was compiled before.) One compile process, this one, unless
    ``TORCHINDUCTOR_COMPILE_THREADS`` says otherwise: TorchInductor's default, one compile process
    a core, left PPO's rollouts slower beside it. ``torch.compile`` turns off ``torch.distributions``'
    argument checks for the whole process; they are turned back to what they were, so that the
    process's other SB3 runs keep theirs (a compiled step states its own ``validate_args``)."""
    copy = types.FunctionType(function.__code__.replace(), function.__globals__, function.__name__)
    options = kernel_options(kernels)
    if "TORCHINDUCTOR_COMPILE_THREADS" not in os.environ:
        options["compile_threads"] = 1
    validate_args = Distribution._validate_args
    try:
        return torch.compile(copy, fullgraph=True, dynamic=False, options=options)
    finally:
        Distribution.set_default_validate_args(validate_args)


def adam_step(parameters: Sequence[torch.Tensor], grads: Sequence[torch.Tensor], exp_avgs: Sequence[torch.Tensor],
              exp_avg_sqs: Sequence[torch.Tensor], steps: Sequence[torch.Tensor], lr: torch.Tensor,
              betas: tuple[float, float], eps: float) -> None:
    """``torch.optim.Adam``'s single-tensor step (torch 2.13.0; no weight decay, amsgrad or
    maximize), which SB3's Adam is on a CPU without ``fused``, in place on the parameters and
    the state :func:`adam_state` gives, its Python floats as float64 tensors where they vary
    (``lr``, the step count), so that they are a compiled step's inputs, not constants compiled in."""
    beta1, beta2 = betas
    for param, grad, exp_avg, exp_avg_sq, step_t in zip(parameters, grads, exp_avgs, exp_avg_sqs, steps):
        step_t += 1
        exp_avg.lerp_(grad, 1 - beta1)
        exp_avg_sq.mul_(beta2).addcmul_(grad, grad, value=1 - beta2)
        step = step_t.to(torch.float64)
        step_size = lr / (1 - beta1**step)
        bias_correction2_sqrt = (1 - beta2**step) ** 0.5
        denom = (exp_avg_sq.sqrt() / bias_correction2_sqrt).add_(eps)
        param.add_(exp_avg * -step_size / denom)  # addcdiv_(exp_avg, denom, value=-step_size), value a tensor


def adam_state(optimizer: torch.optim.Optimizer) -> tuple[list[torch.Tensor], list[torch.Tensor], list[torch.Tensor]]:
    """Adam's moments and step counts of ``optimizer``'s (first group's) parameters, in its order,
    from ``optimizer.state`` (so a saved optimizer resumes with them), made as ``torch.optim.Adam``
    makes them at its first step where it has taken none: ``(exp_avgs, exp_avg_sqs, steps)``."""
    parameters = optimizer.param_groups[0]["params"]
    for p in parameters:
        if not optimizer.state[p]:
            optimizer.state[p] = {"step": torch.tensor(0.0, dtype=_get_scalar_dtype()),
                                  "exp_avg": torch.zeros_like(p, memory_format=torch.preserve_format),
                                  "exp_avg_sq": torch.zeros_like(p, memory_format=torch.preserve_format)}
    states = [optimizer.state[p] for p in parameters]
    return [s["exp_avg"] for s in states], [s["exp_avg_sq"] for s in states], [s["step"] for s in states]
