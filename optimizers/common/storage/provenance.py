"""Where a result came from: the code's commit, the package versions and the machine."""

from __future__ import annotations

import functools
import hashlib
import os
import platform
import subprocess
import sys
from datetime import datetime, timezone
from importlib import metadata
from pathlib import Path
from typing import Any

PACKAGES = ("humanoid-crawl", "gymnasium", "pybullet", "numpy", "stable-baselines3", "torch", "cma", "ray",
            "scipy", "matplotlib", "Jinja2")
"""The distributions whose versions decide a result (or its report)."""

SOURCE = Path(__file__).resolve().parents[3]
"""The folder this package's code was loaded from (a git checkout, when it is one)."""


def _git(*args: str) -> str | None:
    try:
        # --no-optional-locks: `git status` takes no index lock that a user's own git command would meet
        out = subprocess.run(["git", "--no-optional-locks", "-C", str(SOURCE), *args], capture_output=True,
                             text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


def code_commit() -> dict[str, Any]:
    """The commit of the code that is running, and whether its code (the two packages) differs
    from it, new files included (``commit`` None when the code is not a git checkout's, e.g. an
    installed wheel inside some other repository)."""
    top = _git("rev-parse", "--show-toplevel")
    if top is None or Path(top).resolve() != SOURCE:
        return {"commit": None, "modified": None}
    commit = _git("rev-parse", "HEAD")
    status = _git("status", "--porcelain", "--", "optimizers", "humanoid_crawl_env")
    return {"commit": commit, "modified": bool(status) if status is not None else None}


@functools.lru_cache(maxsize=1)
def code_sha256() -> str:
    """SHA-256 of the code of the two packages that are running (``optimizers`` and
    ``humanoid_crawl_env``: every file's path and bytes, compiled ``__pycache__`` left out),
    checkout or installed wheel alike: two results made by the same code have the same."""
    import importlib.util

    digest = hashlib.sha256()
    for name in ("optimizers", "humanoid_crawl_env"):
        spec = importlib.util.find_spec(name)
        if spec is None or spec.origin is None:
            digest.update(f"{name}: not found\n".encode())
            continue
        root = Path(spec.origin).resolve().parent
        for path in sorted(f for f in root.rglob("*") if f.is_file() and "__pycache__" not in f.parts):
            digest.update(f"{name}/{path.relative_to(root).as_posix()}\n".encode())
            digest.update(hashlib.sha256(path.read_bytes()).digest())
    return digest.hexdigest()


@functools.lru_cache(maxsize=1)
def _packages_distributions() -> dict[str, list[str]]:
    """``importlib.metadata.packages_distributions()``, read once a process: it parses every
    installed distribution's file list (0.56 s a call here, called once a finished run by the
    final evaluation's protocol), and what is installed is read once a process anyway (the
    plugin registry's entry points)."""
    return metadata.packages_distributions()


def distribution_versions(module: str) -> dict[str, str]:
    """The installed distributions that provide the top-level ``module`` (a plugin's), with
    their versions; empty for a module no distribution provides (e.g. one on ``sys.path``)."""
    out = {}
    for dist in _packages_distributions().get(module.partition(".")[0], []):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            pass
    return out


def package_versions() -> dict[str, str | None]:
    versions: dict[str, str | None] = {}
    for name in PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = None
    return versions


@functools.lru_cache(maxsize=1)
def _cpuinfo() -> dict[str, str]:
    """The first processor's fields in ``/proc/cpuinfo`` (Linux; empty elsewhere)."""
    fields: dict[str, str] = {}
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            key, sep, value = line.partition(":")
            if sep:
                fields.setdefault(key.strip().lower(), value.strip())
    except OSError:
        pass
    return fields


def _cpu_model() -> str:
    return _cpuinfo().get("model name") or platform.processor() or platform.machine()


def cpu_class() -> str:
    """The kind of CPU a result belongs to: its vendor and the vector instructions PyTorch's
    kernels use on it, named as ``torch.backends.cpu.get_cpu_capability()`` names them
    (``"GenuineIntel AVX512"``, ``"AuthenticAMD AVX2"``), read from ``/proc/cpuinfo`` without
    importing torch. The GA's results are the same on every kind seen so far; CMA-ES's
    (OpenBLAS) and PPO's (PyTorch, MKL) differ between kinds (docs/comparing.md)."""
    vendor = _cpuinfo().get("vendor_id") or platform.machine() or "unknown"
    flags = set(_cpuinfo().get("flags", "").split())
    if {"avx512f", "avx512bw", "avx512vl", "avx512dq"} <= flags:
        isa = "AVX512"
    elif {"avx2", "fma"} <= flags:
        isa = "AVX2"
    else:
        isa = "DEFAULT"
    return f"{vendor} {isa}"


def machine() -> dict[str, Any]:
    return {"platform": platform.platform(), "cpu": _cpu_model(), "cpu_class": cpu_class(), "cpus": os.cpu_count(),
            "python": sys.version.split()[0]}


def session_record(number: int, **where: Any) -> dict[str, Any]:
    """One start of a long job (a run, a library's evolution), as its sessions list keeps it: its
    ``number``, where it went on from (``where``), the time, the code's commit and the machine."""
    return {"session": number, **where, "started": datetime.now(timezone.utc).isoformat(timespec="seconds"),
            **code_commit(), "machine": machine()}


def provenance() -> dict[str, Any]:
    """Commit, package versions, machine and the time, as plain JSON data."""
    return {**code_commit(), "packages": package_versions(), "machine": machine(),
            "time": datetime.now(timezone.utc).isoformat(timespec="seconds")}
