"""A complete optimiser plugin: random search over 1 Hz sine gaits, run by the harness.

    python examples/custom_optimizer.py            # registers "random_search" for this script and runs it

To publish it from your own package, name the class in an entry point (see
docs/writing-an-optimiser.md): ``random_search = "my_package.search:RandomSearch"``. With an entry
point no ``register`` is needed, and ``humanoid-crawl replay`` finds the ``sine_gait`` kind
in a fresh shell by importing the plugin that the ``best.json`` names.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from optimizers import AskTellOptimizer, OpenLoopController, OptimizerConfig


class SineGait(OpenLoopController):
    """Motor j follows amplitude[j] * sin(2 pi t + phase[j]): one 1 Hz cycle for the whole body."""

    kind = "sine_gait"  # its name in best.json; registered when the class is defined

    def __init__(self, amplitude: np.ndarray, phase: np.ndarray) -> None:
        self.amplitude, self.phase = np.asarray(amplitude, float), np.asarray(phase, float)

    def actions(self, times: np.ndarray) -> np.ndarray:
        return self.amplitude * np.sin(2 * np.pi * times[:, None] + self.phase)

    def to_dict(self) -> dict:
        return {"amplitude": self.amplitude.tolist(), "phase": self.phase.tolist()}

    @classmethod
    def from_dict(cls, d: dict) -> SineGait:
        return cls(np.array(d["amplitude"]), np.array(d["phase"]))


@dataclass
class RandomSearchConfig(OptimizerConfig):
    batch_size: int = 20
    """Controllers per batch."""
    max_amplitude: float = 1.0
    """Amplitudes are drawn uniformly from [0, max_amplitude]."""


class RandomSearch(AskTellOptimizer):
    description = "Random search over 1 Hz sine gaits (the plugin example)."
    Config = RandomSearchConfig
    SMOKE_OPTIONS = {"batch_size": 4}

    def __init__(self, config: RandomSearchConfig, problem, seed: int, budget=None) -> None:
        super().__init__(config, problem, seed, budget)
        self.rng = np.random.default_rng(seed)  # all randomness from here: one seed, one result

    def _ask(self) -> list[SineGait]:
        n, amp = self.config.batch_size, self.config.max_amplitude
        return [SineGait(self.rng.uniform(0, amp, 20), self.rng.uniform(0, 2 * np.pi, 20)) for _ in range(n)]

    def _tell(self, controllers, fitness) -> dict[str, float]:
        return {"mean_fitness": float(np.mean(fitness))}  # nothing to learn: the harness keeps the best


if __name__ == "__main__":
    from optimizers import Budget, Problem, registry, run

    with registry.registered("random_search", RandomSearch):
        result = run("random_search", Problem(episode_seconds=5.0), Budget(200.0), seed=0,
                     run_dir="results/random_search")
    print(f"best fitness {result.best_fitness:.3g} after {result.sim_seconds_used:.0f} simulated s; "
          f"files in {result.run_dir}")
