"""A campaign's runner keeps a toy size out of the campaign's own folder.

``experiments/sample-efficiency/run.sh`` takes a dry run's size as arguments, into ``OUT``
(its README, *Dry run*); given to the campaign's folder, those arguments would write toy runs
where the rule's go. Each test runs a copy of the real script in a folder of its own (the
script works from the repository root it sits in), so a runner that let the arguments through
fails there, harmlessly, instead of starting the campaign in this checkout.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
RUNNER = "experiments/sample-efficiency/run.sh"


def _run_copy(tmp_path: Path, args: list[str], out: str | None = None) -> subprocess.CompletedProcess[str]:
    """Run a copy of the campaign's runner (with the steps it sources) from a root of its own,
    which has no Python: any command it reaches fails at once."""
    for name in (RUNNER, "experiments/campaign_steps.sh"):
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(ROOT / name, tmp_path / name)
    env = {k: v for k, v in os.environ.items() if k not in ("OUT", "PYTHON")}
    if out is not None:
        env["OUT"] = out
    return subprocess.run(["bash", str(tmp_path / RUNNER), *args], cwd=tmp_path, env=env, capture_output=True,
                          text=True, timeout=60)


@pytest.mark.parametrize("args", [["--budget", "smoke"], ["--seeds", "1"], ["--episode-seconds", "0.8"],
                                  ["--env-kw", "start_time=0.2"], ["--option", "population_size=4"]])
def test_a_toy_size_is_refused_in_the_campaigns_folder(tmp_path, args):
    done = _run_copy(tmp_path, ["--trust-checkpoint", *args])
    assert done.returncode == 2
    assert done.stderr.splitlines() == [
        f"sample-efficiency: {args[0]} would change the rule's runs in experiments/sample-efficiency (there: "
        "--trust-checkpoint, --workers, --evaluator, --ray-address); a dry run at a toy size needs OUT=/tmp/..."]
    assert not (tmp_path / "experiments/sample-efficiency/sweep-ga").exists()  # refused before anything is made


def test_the_campaigns_folder_takes_where_and_how_trials_run(tmp_path):
    """Arguments that change no run pass the check, and so does a toy size into OUT: the first
    step is reached (and fails here, where there is no Python), not refused."""
    for args, out in ((["--trust-checkpoint", "--workers", "2", "--evaluator=process"], None),
                      (["--budget", "smoke", "--seeds", "1"], str(tmp_path / "dry"))):
        done = _run_copy(tmp_path, args, out)
        assert "would change the rule's runs" not in done.stderr
        assert done.returncode not in (0, 2), done.stderr
        folder = Path(out) if out else tmp_path / "experiments/sample-efficiency"
        assert (folder / "sweep-ga").is_dir() and not (folder / "sweep-ga/.step-done").exists()


def test_a_campaigns_python_imports_its_own_checkouts_code(tmp_path):
    """A campaign started from a checkout other than the one the virtual environment's editable
    install points at (a git worktree, say) runs its own checkout's package: a script under
    ``examples/`` (which Python does not run from the root) imports the root's
    ``humanoid_crawl_env``, not the installed one."""
    shutil.copy(ROOT / "experiments/campaign_steps.sh", tmp_path / "campaign_steps.sh")
    (tmp_path / "humanoid_crawl_env").mkdir()
    (tmp_path / "humanoid_crawl_env/__init__.py").write_text("")
    (tmp_path / "examples").mkdir()
    (tmp_path / "examples/where.py").write_text("import humanoid_crawl_env; print(humanoid_crawl_env.__file__)\n")
    script = (f'cd "{tmp_path}" && source campaign_steps.sh && CAMPAIGN=t && '
              f'step go "{tmp_path}" "{sys.executable}" examples/where.py')
    env = {**os.environ, "PYTHONPATH": ""}
    done = subprocess.run(["bash", "-c", script], env=env, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    assert Path(done.stdout.strip()) == tmp_path / "humanoid_crawl_env/__init__.py"
    assert (tmp_path / ".step-done").exists()
