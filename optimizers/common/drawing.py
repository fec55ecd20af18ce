"""A picture of an oscillator graph (§2.2): hidden oscillators on the left, the 20 motors on
the right, one line per edge (red positive, blue negative weight, thicker for larger |weight|).

Under (anti)symmetry the right motors, which follow their left partners (§2.4), are drawn
hollow and labelled ``= left`` or ``= -left``.

``python -m optimizers.common.drawing best.json graph.png`` draws a saved controller.
"""

from __future__ import annotations

import io
import sys
from pathlib import Path

import numpy as np

from humanoid_crawl_env.body import MOTOR_NAMES, NUM_MOTORS

from .results import write_bytes
from .oscillator_constraints import RIGHT_MOTORS
from .oscillator_graph import OscillatorGraphController


def draw_graph(controller: OscillatorGraphController, path: str | Path, title: str | None = None) -> Path:
    """Draw ``controller``'s graph as a PNG at ``path`` (written atomically); returns the path."""
    from matplotlib.figure import Figure  # no pyplot: no global figure state, no display needed

    graph, constraints = controller.graph, controller.constraints
    n = graph.num_nodes
    motor_y = np.linspace(1.0, 0.0, NUM_MOTORS)
    node_y = np.linspace(1.0, 0.0, n + 2)[1:-1] if n else np.zeros(0)

    fig = Figure(figsize=(8.0, 7.5), dpi=100)
    ax = fig.add_subplot()
    scale = max(1.0, float(np.abs(graph.weights).max(initial=0.0)))
    for s, t, w in zip(graph.sources, graph.targets, graph.weights):
        ax.plot([0.0, 1.0], [node_y[s], motor_y[t]], color="tab:red" if w > 0 else "tab:blue",
                linewidth=0.4 + 3.0 * abs(w) / scale, alpha=0.7, zorder=1)

    follows = set(RIGHT_MOTORS.tolist()) if constraints.symmetry != "none" else set()
    relation = "= left" if constraints.symmetry == "symmetric" else "= -left"
    for j, name in enumerate(MOTOR_NAMES):
        hollow = j in follows
        ax.scatter([1.0], [motor_y[j]], s=40, marker="s", zorder=2,
                   facecolors="white" if hollow else "0.2", edgecolors="0.2")
        ax.text(1.03, motor_y[j], f"{name} ({relation})" if hollow else name, va="center", fontsize=8)
    for i in range(n):
        ax.scatter([0.0], [node_y[i]], s=70, color="tab:orange", edgecolors="0.2", zorder=2)
        ax.text(-0.03, node_y[i], f"{controller.frequencies_hz[i]:.2f} Hz\n{graph.offsets_rad[i]:.2f} rad",
                ha="right", va="center", fontsize=8)

    details = [f"{n} oscillators, {graph.num_edges} edges"]
    if constraints.integral_frequencies:
        details.append(f"integral frequencies ({constraints.frequency_base_hz:g} Hz)")
    if constraints.symmetry != "none":
        details.append(constraints.symmetry)
    ax.set_title(title or "oscillator graph: " + "; ".join(details), fontsize=10)
    ax.set_xlim(-0.45, 1.6)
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
        print("usage: python -m optimizers.common.drawing CONTROLLER.json OUT.png", file=sys.stderr)
        return 2
    try:
        controller, _ = load_controller(args[0])
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    if not isinstance(controller, OscillatorGraphController):
        print(f"error: {args[0]} holds a {controller.kind} controller, not an oscillator graph", file=sys.stderr)
        return 1
    print(draw_graph(controller, args[1]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
