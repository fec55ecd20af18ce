"""The genome of §2.2, a graph of oscillators driving the 20 motors, and the controller it makes.

"The controller graph for these robots had no input, only hidden nodes and motor output
nodes. [...] The hidden nodes were all oscillators with two parameters: frequency and
offset. They were connected to output nodes by weighted edges. The output values were
determined by adding together all of the connected hidden nodes multiplied by the weights
of their respective edges." (§2.2)

So motor ``j`` at time ``t`` (s) receives::

    output_j(t) = sum over edges e into j of  weight_e * sin(2 pi f_s t + offset_s),   s = source(e)

The waveform is a sine (the paper names none; a sine is the smoothest periodic signal, and
with ``offset`` as its phase the paper's two node parameters are exactly frequency and
phase). The action is the output itself; the environment clips it to [-1, 1] and scales it
by the motor strength (N·m). The controller is open-loop: it never reads the observation.
Several edges may join the same node and motor; their weights then add.

The §2.4 constraints (:class:`~.oscillator_constraints.Constraints`) belong to the controller and are
saved with it. JSON layout (``to_dict``)::

    {"waveform": "sine",
     "constraints": {"integral_frequencies": false, "frequency_base_hz": 1.0, "symmetry": "none"},
     "nodes": [{"frequency_hz": 1.37, "offset_rad": 0.52}, ...],         # hidden node i = list position
     "edges": [{"source": 0, "target": "left_knee_flexion", "weight": -0.4}, ...]}

``frequency_hz`` is the node's gene; under integral frequencies each node also shows
``integral_frequency_hz``, the rounded frequency it runs at (derived, ignored on load).

The outputs are the body's (:class:`~humanoid_crawl_env.action_layout.ActionLayout`): the 20
motors by default, or on ``actuation="muscle"`` the 46 muscles, whose excitations the env
clips to [0, 1]; such a graph's JSON says so with ``"actuation": "muscle"`` and its edges
name muscles.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from humanoid_crawl_env.action_layout import LAYOUTS, TORQUE_LAYOUT, ActionLayout

from ..contract.controllers import OpenLoopController
from .oscillator_constraints import Constraints

TWO_PI = 2.0 * math.pi
WAVEFORM = "sine"
FILE_LIMITS = {"nodes": 1_000, "edges": 10_000, "frequency_hz": 1_000.0, "offset_rad": 1_000.0, "weight": 1_000.0}
"""What a saved graph may hold (a file someone sent must not cost gigabytes to replay): 1,000
nodes and 10,000 edges (evolved graphs have tens; replaying the limit holds 12 M numbers), and
frequencies, offsets and weights of magnitude up to 1,000 (evolved ones are below 10)."""


def frozen_array(values: Any, dtype: type) -> np.ndarray:
    """``values`` as a flat, read-only array of ``dtype``: a field of a frozen controller family."""
    array = np.array(values, dtype=dtype).reshape(-1)
    array.flags.writeable = False
    return array


@dataclass(frozen=True, eq=False)
class OscillatorGraph:
    """Hidden oscillator nodes and weighted edges from them to motor outputs (§2.2). Immutable.

    Node ``i`` has ``frequencies_hz[i]`` (its gene frequency, Hz, >= 0) and ``offsets_rad[i]``
    (its phase, rad). Edge ``e`` runs from node ``sources[e]`` to motor ``targets[e]``
    (an index into ``MOTORS``, or into ``layout``'s outputs) with ``weights[e]`` (a fraction of
    the motor's strength, or of a muscle's full excitation).
    """

    frequencies_hz: np.ndarray
    offsets_rad: np.ndarray
    sources: np.ndarray
    targets: np.ndarray
    weights: np.ndarray
    layout: ActionLayout = TORQUE_LAYOUT
    """What the outputs drive: the torque motors (default) or the muscles."""

    def __post_init__(self) -> None:
        for name, dtype in (("frequencies_hz", np.float64), ("offsets_rad", np.float64),
                            ("sources", np.int64), ("targets", np.int64), ("weights", np.float64)):
            object.__setattr__(self, name, frozen_array(getattr(self, name), dtype))
        if len(self.offsets_rad) != len(self.frequencies_hz):
            raise ValueError(f"{len(self.frequencies_hz)} frequencies but {len(self.offsets_rad)} offsets")
        if not len(self.sources) == len(self.targets) == len(self.weights):
            raise ValueError("sources, targets and weights must have one entry per edge")
        for name in ("frequencies_hz", "offsets_rad", "weights"):
            if not np.isfinite(getattr(self, name)).all():
                raise ValueError(f"{name} must be finite")
        if np.any(self.frequencies_hz < 0):
            raise ValueError(f"frequencies must be >= 0 Hz; got {self.frequencies_hz.tolist()}")
        if np.any((self.sources < 0) | (self.sources >= self.num_nodes)):
            raise ValueError(f"edge sources must be hidden nodes 0..{self.num_nodes - 1}; got {self.sources.tolist()}")
        n = self.layout.size
        if np.any((self.targets < 0) | (self.targets >= n)):
            raise ValueError(f"edge targets must be outputs 0..{n - 1} ({self.layout.actuation}); "
                             f"got {self.targets.tolist()}")

    @property
    def num_nodes(self) -> int:
        return len(self.frequencies_hz)

    @property
    def num_edges(self) -> int:
        return len(self.weights)

    def outputs(self, times: np.ndarray, frequencies_hz: np.ndarray | None = None) -> np.ndarray:
        """(len(times), outputs) motor (or muscle) outputs at ``times`` (s), vectorised over time.

        ``frequencies_hz`` overrides the gene frequencies (the integral constraint passes
        the rounded ones). Each edge's term is added in edge order, so the sum is exactly
        reproducible.
        """
        t = np.asarray(times, dtype=np.float64).reshape(-1)
        f = self.frequencies_hz if frequencies_hz is None else frequencies_hz
        oscillators = np.sin(np.multiply.outer(t, TWO_PI * f) + self.offsets_rad)  # (T, nodes)
        terms = oscillators[:, self.sources] * self.weights  # (T, edges)
        out = np.zeros((len(t), self.layout.size))
        for e, motor in enumerate(self.targets.tolist()):
            out[:, motor] += terms[:, e]
        return out


class OscillatorGraphController(OpenLoopController):
    """An :class:`OscillatorGraph` under its §2.4 :class:`Constraints`, as an open-loop controller."""

    kind = "oscillator_graph"

    def __init__(self, graph: OscillatorGraph, constraints: Constraints = Constraints()) -> None:
        bad = np.setdiff1d(graph.targets, constraints.free_outputs(graph.layout))
        if len(bad):
            raise ValueError(f"under {constraints.symmetry} constraints the right outputs follow their left "
                             f"partners; edges may not end on {[graph.layout.names[i] for i in bad]}")
        self.graph = graph
        self.constraints = constraints
        self._frequencies_hz = constraints.frequencies(graph.frequencies_hz)

    @property
    def frequencies_hz(self) -> np.ndarray:
        """The frequencies (Hz) the oscillators run at (the genes, rounded if integral, §2.4)."""
        return self._frequencies_hz

    def actions(self, times: np.ndarray) -> np.ndarray:
        """(len(times), 20) actions at ``times`` (s): the graph's outputs under the constraints."""
        return self.constraints.apply_symmetry(self.graph.outputs(times, self._frequencies_hz), self.graph.layout)

    @property
    def layout(self) -> ActionLayout:
        """What this controller's outputs drive (:class:`~humanoid_crawl_env.action_layout.ActionLayout`)."""
        return self.graph.layout

    def to_dict(self) -> dict[str, Any]:
        g = self.graph
        body = {} if g.layout.actuation == "torque" else {"actuation": g.layout.actuation}
        return {
            **body,
            "waveform": WAVEFORM,
            "constraints": self.constraints.to_dict(),
            "nodes": [self._node_dict(i) for i in range(g.num_nodes)],
            "edges": [{"source": int(s), "target": g.layout.names[int(t)], "weight": float(w)}
                      for s, t, w in zip(g.sources, g.targets, g.weights)],
        }

    def _node_dict(self, i: int) -> dict[str, float]:
        node = {"frequency_hz": float(self.graph.frequencies_hz[i]), "offset_rad": float(self.graph.offsets_rad[i])}
        if self.constraints.integral_frequencies:  # for the reader; derived, so ignored on load
            node["integral_frequency_hz"] = float(self._frequencies_hz[i])
        return node

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> OscillatorGraphController:
        """A controller from its JSON, within the schema's limits (:data:`FILE_LIMITS`)."""
        if not isinstance(d, Mapping) or not isinstance(d.get("nodes"), list) or not isinstance(d.get("edges"), list):
            raise ValueError("an oscillator graph is {'nodes': [...], 'edges': [...], ...}")
        if len(d["nodes"]) > FILE_LIMITS["nodes"] or len(d["edges"]) > FILE_LIMITS["edges"]:
            raise ValueError(f"a saved graph has at most {FILE_LIMITS['nodes']} nodes and {FILE_LIMITS['edges']} "
                             f"edges; got {len(d['nodes'])} and {len(d['edges'])}")
        for what, values in (("frequency_hz", [n.get("frequency_hz") for n in d["nodes"] if isinstance(n, Mapping)]),
                             ("offset_rad", [n.get("offset_rad") for n in d["nodes"] if isinstance(n, Mapping)]),
                             ("weight", [e.get("weight") for e in d["edges"] if isinstance(e, Mapping)])):
            bad = [v for v in values if isinstance(v, bool) or not isinstance(v, (int, float))
                   or not abs(v) <= FILE_LIMITS[what]]
            if bad:
                raise ValueError(f"every {what} must be a number of magnitude <= {FILE_LIMITS[what]:g}; got {bad[:3]}")
        if d.get("waveform", WAVEFORM) != WAVEFORM:
            raise ValueError(f"unknown waveform {d['waveform']!r}; only {WAVEFORM!r} is known")
        nodes, edges = d["nodes"], d["edges"]
        if not all(isinstance(x, Mapping) for x in nodes + edges):
            raise ValueError("every node is {'frequency_hz', 'offset_rad'} and every edge {'source', 'target', 'weight'}")
        actuation = d.get("actuation", "torque")
        if actuation not in LAYOUTS:
            raise ValueError(f"unknown actuation {actuation!r}; known: {', '.join(map(repr, LAYOUTS))}")
        layout = LAYOUTS[actuation]
        unknown = [e.get("target") for e in edges if e.get("target") not in layout.names]
        if unknown:
            kind = "motors" if actuation == "torque" else "muscles"
            raise ValueError(f"edges end on unknown {kind} {unknown[:5]}; {kind}: {list(layout.names)}")
        sources = [e.get("source") for e in edges]
        bad = [s for s in sources if isinstance(s, bool) or not isinstance(s, int) or not 0 <= s < len(nodes)]
        if bad:  # an index, never truncated from a float
            allowed = f"an integer in 0..{len(nodes) - 1}" if nodes else "but the graph has no nodes"
            raise ValueError(f"every edge's source is a node index, {allowed}; got {bad[:3]}")
        graph = OscillatorGraph(
            frequencies_hz=[float(n["frequency_hz"]) for n in nodes],
            offsets_rad=[float(n["offset_rad"]) for n in nodes],
            sources=sources,
            targets=[layout.names.index(e["target"]) for e in edges],
            weights=[float(e["weight"]) for e in edges],
            layout=layout,
        )
        return cls(graph, Constraints.from_dict(d.get("constraints", {})))

    def __repr__(self) -> str:
        c = self.constraints
        return (f"OscillatorGraphController({self.graph.num_nodes} nodes, {self.graph.num_edges} edges, "
                f"integral={c.integral_frequencies}, symmetry={c.symmetry!r})")
