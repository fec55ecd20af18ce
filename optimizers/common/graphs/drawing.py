"""A picture of an oscillator graph (§2.2): hidden oscillators in the middle, the 20 motors on
the right, one line per edge (red positive, blue negative weight, thicker for larger |weight|).

A closed-loop graph (§4, :mod:`.sensory_graph`) has its sensor nodes on their own side, the
left (green diamonds, labelled with their channels), with dashed lines to the oscillators
they modulate and dotted lines to the motors they drive as reflexes.

Under (anti)symmetry the right motors, which follow their left partners (§2.4), are drawn
hollow and labelled ``= left`` or ``= -left``.

``python -m optimizers.common.graphs.drawing best.json graph.png`` draws a saved controller.
"""

from __future__ import annotations

import io
import sys
from pathlib import Path

import numpy as np

from ..storage.results import write_bytes
from .oscillator_graph import OscillatorGraphController
from .sensors import CHANNELS
from .sensory_graph import SensoryGraphController

SENSOR_X = -1.0
"""Where the sensor column stands (oscillators at 0, motors at 1)."""


def _column(n: int) -> np.ndarray:
    return np.linspace(1.0, 0.0, n + 2)[1:-1] if n else np.zeros(0)


def draw_graph(controller: OscillatorGraphController | SensoryGraphController, path: str | Path,
               title: str | None = None) -> Path:
    """Draw ``controller``'s graph as a PNG at ``path`` (written atomically); returns the path."""
    from matplotlib.figure import Figure  # no pyplot: no global figure state, no display needed

    graph, constraints = controller.graph, controller.constraints
    sensors = controller.sensors if isinstance(controller, SensoryGraphController) else None
    n = graph.num_nodes
    outputs = graph.layout  # the 20 motors, or the muscle body's 46 muscles
    motor_y = np.linspace(1.0, 0.0, outputs.size)
    node_y = _column(n)

    fig = Figure(figsize=(11.0 if sensors is not None else 8.0, 7.5), dpi=100)
    ax = fig.add_subplot()
    weights = [graph.weights] + ([sensors.weights] if sensors is not None else [])
    scale = max(1.0, max(float(np.abs(w).max(initial=0.0)) for w in weights))

    def edge(x0: float, y0: float, x1: float, y1: float, w: float, style: str = "-") -> None:
        ax.plot([x0, x1], [y0, y1], style, color="tab:red" if w > 0 else "tab:blue",
                linewidth=0.4 + 3.0 * abs(w) / scale, alpha=0.7, zorder=1)

    for s, t, w in zip(graph.sources, graph.targets, graph.weights):
        edge(0.0, node_y[s], 1.0, motor_y[t], w)
    if sensors is not None:
        sensor_y = _column(sensors.num_sensors)
        for s, t, to_motor, w in zip(sensors.sources, sensors.targets, sensors.to_motor, sensors.weights):
            if to_motor:
                edge(SENSOR_X, sensor_y[s], 1.0, motor_y[t], w, ":")
            else:
                edge(SENSOR_X, sensor_y[s], 0.0, node_y[t], w, "--")
        for k, channel in enumerate(sensors.channels):
            ax.scatter([SENSOR_X], [sensor_y[k]], s=70, marker="D", color="tab:green", edgecolors="0.2", zorder=2)
            ax.text(SENSOR_X - 0.03, sensor_y[k], CHANNELS[int(channel)], ha="right", va="center", fontsize=8)

    follows = set(outputs.right.tolist()) if constraints.symmetry != "none" else set()
    relation = "= left" if constraints.symmetry == "symmetric" else "= -left"
    for j, name in enumerate(outputs.names):
        hollow = j in follows
        ax.scatter([1.0], [motor_y[j]], s=40, marker="s", zorder=2,
                   facecolors="white" if hollow else "0.2", edgecolors="0.2")
        ax.text(1.03, motor_y[j], f"{name} ({relation})" if hollow else name, va="center", fontsize=8)
    for i in range(n):
        ax.scatter([0.0], [node_y[i]], s=70, color="tab:orange", edgecolors="0.2", zorder=2)
        ax.text(-0.03, node_y[i], f"{controller.frequencies_hz[i]:.2f} Hz\n{graph.offsets_rad[i]:.2f} rad",
                ha="right", va="center", fontsize=8)

    details = [f"{n} oscillators, {graph.num_edges} edges"]
    if sensors is not None:
        reflexes = int(sensors.to_motor.sum())
        details.append(f"{sensors.num_sensors} sensors ({sensors.num_edges - reflexes} modulations, {reflexes} reflexes)")
    if constraints.integral_frequencies:
        details.append(f"integral frequencies ({constraints.frequency_base_hz:g} Hz)")
    if constraints.symmetry != "none":
        details.append(constraints.symmetry)
    ax.set_title(title or "oscillator graph: " + "; ".join(details), fontsize=10)
    ax.set_xlim(SENSOR_X - 0.55 if sensors is not None else -0.45, 1.6)
    ax.set_ylim(-0.05, 1.05)
    ax.axis("off")
    fig.tight_layout()

    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    path = Path(path)
    write_bytes(path, buffer.getvalue())
    return path


def main(argv: list[str] | None = None) -> int:
    from .controller_files import load_controller

    args = sys.argv[1:] if argv is None else argv
    if len(args) != 2:
        print("usage: python -m optimizers.common.graphs.drawing CONTROLLER.json OUT.png", file=sys.stderr)
        return 2
    try:
        controller, _ = load_controller(args[0])
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    if not isinstance(controller, (OscillatorGraphController, SensoryGraphController)):
        print(f"error: {args[0]} holds a {controller.kind} controller, not an oscillator graph", file=sys.stderr)
        return 1
    print(draw_graph(controller, args[1]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
