"""Evaluator backends: serial, process pool and Ray give bit-identical fitness."""

import numpy as np
import pytest

from custom_optimizer import SineGait
from optimizers.common.trials.evaluation import ProcessEvaluator, make_evaluator


def _gaits(n=6, seed=1):
    rng = np.random.default_rng(seed)
    return [SineGait(rng.uniform(0, 1, 20), rng.uniform(0, 6.3, 20)) for _ in range(n)]


@pytest.mark.slow
def test_serial_process_and_ray_agree_bit_for_bit(tiny_problem):
    gaits = _gaits()
    results = {}
    for kind in ("serial", "process", "ray"):
        with make_evaluator(kind, tiny_problem, workers=2) as ev:
            results[kind] = ev.evaluate(gaits)
            again = ev.evaluate(gaits)  # the workers' live envs give the same again
        assert again == results[kind]
    assert results["serial"] == results["process"] == results["ray"]
    assert len({r.fitness for r in results["serial"]}) == len(gaits)  # different gaits differ
    assert all(r.sim_seconds == 2.0 for r in results["serial"])


def test_process_pool_keeps_one_env_per_worker(tiny_problem):
    import os
    from collections import defaultdict

    envs_of = defaultdict(set)
    with ProcessEvaluator(tiny_problem, workers=2) as ev:
        for _ in range(2):
            ev.evaluate(_gaits(8))
            for pid, env in ev._pool.map(_worker_identity, range(16)):
                envs_of[pid].add(env)
    assert 1 <= len(envs_of) <= 2 and os.getpid() not in envs_of
    assert all(len(envs) == 1 for envs in envs_of.values())  # the same live env, batch after batch


def _worker_identity(_):
    import os

    from optimizers.common.trials import evaluation

    return os.getpid(), id(evaluation._worker["envs"].get(None)[1])


@pytest.mark.parametrize("kind, workers, message", [("gpu", None, "accepted: serial, process, ray"),
                                                     ("process", 0, "positive integer")])
def test_bad_evaluator_settings_are_clear(tiny_problem, kind, workers, message):
    with pytest.raises(ValueError, match=message):
        make_evaluator(kind, tiny_problem, workers=workers)


class KillsItsWorker(SineGait):
    """A gait whose trials kill the worker process running them (as an OOM kill or a crash would)
    once for each of ``markers``, each made as it dies; then its trials run normally."""

    kind = "kills_its_worker_sine_gait"

    def __init__(self, amplitude, phase, *markers: str) -> None:
        super().__init__(amplitude, phase)
        self.markers = markers

    def actions(self, times):
        import os

        for marker in self.markers:
            if not os.path.exists(marker):
                open(marker, "w").close()
                os._exit(1)
        return super().actions(times)

    def to_dict(self) -> dict:
        return super().to_dict() | {"markers": list(self.markers)}

    @classmethod
    def from_dict(cls, d):
        return cls(d["amplitude"], d["phase"], *d["markers"])


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["process", "ray"])
def test_a_dead_worker_gets_the_generation_run_again_on_fresh_workers(kind, tiny_problem, tmp_path, capsys):
    from optimizers import Budget
    from optimizers.common.running.runner import RunSpec, WorkersDied, _evaluate_batch

    gaits = _gaits(4)
    with make_evaluator("serial", tiny_problem) as serial:
        expected = serial.evaluate(gaits)
    with make_evaluator(kind, tiny_problem, workers=2) as ev:
        dying = [KillsItsWorker(g.amplitude, g.phase, str(tmp_path / "first")) for g in gaits]
        spec = RunSpec("test", tiny_problem, Budget(100.0), 0)
        assert _evaluate_batch(spec, ev, dying, 0) == expected  # a worker died: the batch ran again, identically
        assert "test: a worker died" in capsys.readouterr().err
        # on the same (fresh) workers: a gait that kills its worker at each of two attempts fails the run
        twice = KillsItsWorker(gaits[0].amplitude, gaits[0].phase, str(tmp_path / "second-a"), str(tmp_path / "second-b"))
        with pytest.raises(WorkersDied, match="died twice in generation 1"):
            _evaluate_batch(spec, ev, [twice], 0)
