"""A trainer's phases timed for the bench (:func:`optimizers.common.timed_methods`): each call
reported under its phase, once, and every method its class's own again afterwards, raised or not."""

from __future__ import annotations

import pytest

from optimizers.common import TRAINING_PHASE, UPDATE_PHASE, timed_methods


class Model:
    def learn(self, steps: int) -> int:
        for _ in range(steps):
            self.train()
        return steps

    def train(self) -> str:
        return "base"


class CompiledModel(Model):
    def train(self) -> str:
        return "compiled"


class Inheriting(Model):
    pass


def test_each_call_is_reported_once_under_its_phase_and_the_methods_come_back():
    own = Model.learn, Model.train, CompiledModel.train
    reported: list[tuple[str, float]] = []
    phases = {(Model, "learn"): TRAINING_PHASE, (Model, "train"): UPDATE_PHASE, (CompiledModel, "train"): UPDATE_PHASE,
              (Inheriting, "learn"): TRAINING_PHASE}
    with timed_methods(lambda phase, seconds: reported.append((phase, seconds)), phases):
        assert CompiledModel().learn(3) == 3 and Model().train() == "base"
    assert [phase for phase, _ in reported] == [UPDATE_PHASE] * 3 + [TRAINING_PHASE, UPDATE_PHASE]
    assert all(seconds >= 0 for _, seconds in reported)
    assert (Model.learn, Model.train, CompiledModel.train) == own and "learn" not in vars(Inheriting)


def test_the_methods_come_back_when_the_block_raises():
    with pytest.raises(RuntimeError), timed_methods(lambda phase, seconds: None, {(Model, "train"): UPDATE_PHASE}):
        assert Model.train.__name__ == "timed_method"
        raise RuntimeError("stopped")
    assert Model().train() == "base" and Model.train.__name__ == "train"
