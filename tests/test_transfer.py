"""humanoid-crawl transfer: every run's best, open loop or closed loop, replayed in MuJoCo."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import pytest

pytest.importorskip("mujoco", reason="mujoco is not installed (it is in the test install: pip install '.[test]')")

from optimizers import Budget, Problem, compare  # noqa: E402
from optimizers.common.graphs.controller_files import load_controller  # noqa: E402
from optimizers.common.contract.controllers import rollout  # noqa: E402
from optimizers.common.running.transfer import transfer_folder, transfer_problem  # noqa: E402

from conftest import built_once  # noqa: E402

TINY = Problem(episode_seconds=2.0, env_kwargs={"start_time": 0.5})


def _comparison(out):
    compare(["random_search", "ppo"], TINY, Budget.parse("smoke"), seeds=[0], out_dir=out,
            options={"random_search": {"batch_size": 4}}, evaluator="serial", suite_episodes=1)


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """A smoke-budget comparison of an open-loop and a closed-loop optimiser, run once for the
    session (every worker that runs these tests shares it) and copied here, since the tests
    write their transfers into it."""
    out = tmp_path_factory.mktemp("transfer") / "comparison"
    shutil.copytree(built_once(tmp_path_factory, "transfer-comparison", _comparison), out)
    return out


@pytest.mark.slow
def test_every_best_is_replayed_in_mujoco_and_the_fraction_kept_recorded(folder):
    done, errors = transfer_folder(folder, "mujoco")
    assert errors == {} and set(done) == {"random_search-seed0", "ppo-seed0"}
    for name, t in done.items():
        doc = json.loads((folder / name / "transfer.json").read_text())["mujoco"]
        final = json.loads((folder / name / "final.json").read_text())
        assert doc["source_fitness"] == final["fitness"] and doc["trained_in"] == "pybullet"
        assert doc["kept"] == pytest.approx(doc["fitness"] / final["fitness"])
        # the recorded fitness is one trial of the same controller on the same problem, on MuJoCo
        controller, problem = load_controller(folder / name / "best.json")
        env = transfer_problem(problem, "mujoco").make_env()
        assert rollout(env, controller, transfer_problem(problem, "mujoco")).fitness == doc["fitness"]
        env.close()
    assert "Transfer to mujoco" in (folder / "summary.md").read_text()
    assert 'id="transfer"' in (folder / "report.html").read_text()
    assert "| ppo-seed0 | pybullet |" in (folder / "transfer.md").read_text()


def test_a_run_that_cannot_be_replayed_is_reported_and_the_others_go_on(tmp_path, folder):
    import shutil

    shutil.copytree(folder / "random_search-seed0", tmp_path / "random_search-seed0")
    shutil.copytree(folder / "random_search-seed0", tmp_path / "broken-seed0")
    (tmp_path / "broken-seed0" / "best.json").write_text("{not json")
    done, errors = transfer_folder(tmp_path, "mujoco")
    assert set(done) == {"random_search-seed0"} and "broken-seed0" in errors


def test_transfer_command(folder):
    out = subprocess.run([sys.executable, "-m", "optimizers.common.cli", "transfer", str(folder / "random_search-seed0"),
                          "--engine", "mujoco"], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert "random_search-seed0: fitness" in out.stdout and "in mujoco (kept" in out.stdout
    bad = subprocess.run([sys.executable, "-m", "optimizers.common.cli", "transfer", str(folder), "--engine", "ode"],
                         capture_output=True, text=True, timeout=300)
    assert bad.returncode != 0 and "engine must be one of ('pybullet', 'mujoco')" in bad.stderr


def test_without_the_engine_installed_transfer_ends_in_one_line_and_rewrites_nothing(tmp_path):
    """As if MuJoCo were not installed: one line saying how to install it, before any run is
    tried, and the folder's files (an earlier transfer.md among them) left as they were."""
    out = tmp_path / "comparison"
    compare(["random_search"], TINY, Budget(8.0), seeds=[0], out_dir=out, options={"random_search": {"batch_size": 4}},
            evaluator="serial", suite_episodes=1)
    (out / "transfer.md").write_text("an earlier transfer, made where MuJoCo is installed\n")
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    code = "import sys; sys.modules['mujoco'] = None; from optimizers.common.cli import main; sys.exit(main(sys.argv[1:]))"
    bad = subprocess.run([sys.executable, "-c", code, "transfer", str(out), "--engine", "mujoco"],
                         capture_output=True, text=True, timeout=300)
    assert bad.returncode != 0 and bad.stderr.count("\n") == 1, bad.stderr
    assert "the MuJoCo twin needs the mujoco package: pip install 'humanoid-crawl[mujoco]'" in bad.stderr
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before


def test_training_in_mujoco_on_the_pool_and_transferring_back_to_pybullet(tmp_path):
    """--env-kw engine=mujoco: a comparison runs on MuJoCo (process pool, open-loop fast path),
    its robustness suite leaves out the worlds MuJoCo lacks (and says why), and its bests
    transfer back to PyBullet."""
    problem = Problem(episode_seconds=2.0, env_kwargs={"start_time": 0.5, "engine": "mujoco"})
    serial = compare(["random_search"], problem, Budget(8.0), seeds=[0], out_dir=tmp_path / "serial",
                     options={"random_search": {"batch_size": 4}}, evaluator="serial", suite_episodes=2)
    pool = compare(["random_search"], problem, Budget(8.0), seeds=[0], out_dir=tmp_path / "pool",
                   options={"random_search": {"batch_size": 4}}, evaluator="process", workers=2, suite_episodes=2)
    assert not serial.failed and serial.final["random_search-seed0"] == pool.final["random_search-seed0"]
    final = serial.final["random_search-seed0"]
    assert all("fitness" in final["suite"][name] for name in final["suite"])  # MuJoCo has every world of the suite
    assert final["suite"]["rough"]["distance"] != final["suite"]["nominal"]["distance"]
    done, errors = transfer_folder(tmp_path / "serial", "pybullet")
    assert errors == {} and done["random_search-seed0"]["trained_in"] == "mujoco"



def test_transfer_replays_the_very_trials_of_the_final_evaluation(tmp_path):
    """On a varied problem: the final evaluation's episode count and seeds, so 'kept' compares like with like."""
    noisy = Problem(episode_seconds=2.0, env_kwargs={"start_time": 0.5, "start_noise": 0.01})
    compare(["random_search"], noisy, Budget(8.0), seeds=[0], out_dir=tmp_path, final_episodes=3,
            options={"random_search": {"batch_size": 4}}, evaluator="serial", suite_episodes=1)
    done, errors = transfer_folder(tmp_path, "mujoco")
    assert errors == {} and done["random_search-seed0"]["episodes"] == 3


def test_transfer_with_the_suite_runs_the_robustness_suite_in_the_other_engine(tmp_path, folder):
    import shutil

    from optimizers.common.trials.evaluation import SerialEvaluator
    from optimizers.common.trials.robustness import run_suite

    shutil.copytree(folder / "random_search-seed0", tmp_path / "random_search-seed0")
    done, errors = transfer_folder(tmp_path / "random_search-seed0", "mujoco", suite_episodes=1)
    t, final = done["random_search-seed0"], json.loads((tmp_path / "random_search-seed0" / "final.json").read_text())
    controller, problem = load_controller(tmp_path / "random_search-seed0" / "best.json")
    twin = transfer_problem(problem, "mujoco")
    with SerialEvaluator(twin) as ev:
        suite = run_suite(controller, twin, ev, 1)
    assert errors == {} and t["suite"] == suite["conditions"] and t["robust_fitness"] == suite["robust_fitness"]
    assert t["robust_kept"] == pytest.approx(suite["robust_fitness"] / final["robust_fitness"])
    assert json.loads((tmp_path / "random_search-seed0" / "transfer.json").read_text())["mujoco"]["suite_episodes"] == 1

    # what it wrote reads back; a sent transfer.json with a bad suite is refused by field name
    from optimizers.common.storage.run_files import RunFileError, read_transfer

    path = tmp_path / "random_search-seed0" / "transfer.json"
    assert read_transfer(path.parent)["mujoco"]["robust_fitness"] == t["robust_fitness"]
    doc = json.loads(path.read_text())
    doc["mujoco"]["suite"]["nominal"]["fitness"] = "1e999"
    path.write_text(json.dumps(doc))
    with pytest.raises(RunFileError, match=r"mujoco\.suite\.nominal.*'fitness'"):
        read_transfer(path.parent)
    doc["mujoco"]["suite"]["nominal"]["fitness"] = 0.001
    del doc["mujoco"]["robust_fitness"]
    path.write_text(json.dumps(doc))
    with pytest.raises(RunFileError, match="robust_fitness"):
        read_transfer(path.parent)
