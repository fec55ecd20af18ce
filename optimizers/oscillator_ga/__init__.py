"""The oscillator-graph genetic algorithm of Rosen (2008), the optimiser ``ga``.

genome        the graph of oscillators and edges, and its open-loop controller (§2.2)
mutation      initial random graphs and mutation, scaled by temperature (§2.2, §2.4)
constraints   integral frequencies, symmetry and antisymmetry (§2.4)
optimizer     OscillatorGA and GAConfig: survivors, offspring, annealing (§2.3, §2.4)
presets       the paper's runs by name: distance, efficiency, annealed, integral, symmetric, antisymmetric
drawing       a PNG of a graph
"""

from .constraints import SYMMETRIES, Constraints
from .drawing import draw_graph
from .genome import OscillatorGraph, OscillatorGraphController
from .mutation import mutate, random_graph
from .optimizer import GAConfig, OscillatorGA
from .presets import PRESET_FITNESS, PRESETS

__all__ = [
    "OscillatorGA", "GAConfig", "OscillatorGraph", "OscillatorGraphController", "Constraints",
    "SYMMETRIES", "PRESETS", "PRESET_FITNESS", "mutate", "random_graph", "draw_graph",
]
