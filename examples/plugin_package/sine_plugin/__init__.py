"""A (1 + lambda) evolution strategy over sine gaits: a humanoid-crawl plugin with a controller
kind of its own, published through the ``humanoid_crawl.optimizers`` entry point (no
``register`` needed)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from optimizers import AskTellOptimizer, OpenLoopController, OptimizerConfig


class SineESGait(OpenLoopController):
    """Motor j follows offset[j] + amplitude[j] sin(2 pi f t + phase[j])."""

    kind = "sine_es_gait"  # registered when this module is imported; best.json names this plugin

    def __init__(self, frequency_hz: float, offset, amplitude, phase) -> None:
        self.frequency_hz = float(frequency_hz)
        self.offset, self.amplitude, self.phase = (np.asarray(x, dtype=float) for x in (offset, amplitude, phase))

    def actions(self, times: np.ndarray) -> np.ndarray:
        return self.offset + self.amplitude * np.sin(2 * np.pi * self.frequency_hz * times[:, None] + self.phase)

    def to_dict(self) -> dict:
        return {"frequency_hz": self.frequency_hz, "offset": self.offset.tolist(),
                "amplitude": self.amplitude.tolist(), "phase": self.phase.tolist()}

    @classmethod
    def from_dict(cls, d: dict) -> SineESGait:
        return cls(d["frequency_hz"], d["offset"], d["amplitude"], d["phase"])


@dataclass
class SineESConfig(OptimizerConfig):
    offspring: int = 10
    """Mutated copies of the parent per generation (lambda)."""
    sigma: float = 0.1
    """Standard deviation of each mutation step, in units of the action range."""
    frequency_hz: float = 1.0
    """Hz, the gait's one frequency."""


class SineES(AskTellOptimizer):
    description = "(1 + lambda) evolution strategy over one-frequency sine gaits (a plugin in its own package)."
    Config = SineESConfig
    SMOKE_OPTIONS = {"offspring": 2}

    def __init__(self, config: SineESConfig, problem, seed: int, budget=None) -> None:
        super().__init__(config, problem, seed, budget)
        self.rng = np.random.default_rng(seed)
        self.parent = np.zeros(60)  # offsets, amplitudes, phases of the 20 motors
        self.parent_fitness = -np.inf
        self._children: list[np.ndarray] = []

    def _gait(self, x: np.ndarray) -> SineESGait:
        return SineESGait(self.config.frequency_hz, x[:20], x[20:40], x[40:])

    def _ask(self) -> list[SineESGait]:
        self._children = [self.parent + self.rng.normal(0, self.config.sigma, 60) for _ in range(self.config.offspring)]
        return [self._gait(x) for x in self._children]

    def _tell(self, controllers, fitness) -> dict[str, float]:
        best = int(np.argmax(fitness))
        if fitness[best] > self.parent_fitness:
            self.parent, self.parent_fitness = self._children[best], fitness[best]
        return {"parent_fitness": float(self.parent_fitness)}
