"""What an action drives: the 20 torque motors or the 46 muscles, as a controller sees it.

A controller's outputs are one number per entry of the env's action: a motor's torque as a
fraction of its strength, in [-1, 1] (``actuation="torque"``, the paper's body), or a muscle's
excitation in [0, 1] (``actuation="muscle"``, :mod:`.muscles`). :class:`ActionLayout` holds the
names, the bounds and the mirror table of each, so that a controller (an oscillator graph, a
bank, a policy) takes its output size and its §2.4 symmetry from the body it drives, not from
the torque body's 20 motors.

Symmetry (§2.4: "the torque on the right knee joint [...] the same, or the opposite, of the
torque on the left knee joint"): a right output follows a left partner. For motors the
partner is the mirror motor, times its mirror sign (and times -1 when antisymmetric). A muscle
cannot pull negatively, so the opposite torque on the right knee is the right knee's other
muscle pulling as the left one does: antisymmetric, a right muscle follows its mirror's
antagonist (the left extensor drives the right flexor; a biarticular muscle's antagonist is
:data:`~.muscles.BIARTICULAR_ANTAGONISTS`'). The mid-line outputs (waist, neck) stay
free in either layout.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .body import MIRROR_INDEX, MIRROR_SIGN, MOTOR_NAMES
from .muscles import MUSCLE_ANTAGONIST_INDEX, MUSCLE_MIRROR_INDEX, MUSCLE_NAMES, MUSCLES


@dataclass(frozen=True, eq=False)
class ActionLayout:
    """The outputs of one body: names, bounds, and who follows whom under (anti)symmetry."""

    actuation: str
    """``"torque"`` or ``"muscle"`` (the env keyword)."""
    names: tuple[str, ...]
    low: float
    """The action's lower bound: -1 (motors) or 0 (muscles)."""
    right: np.ndarray
    """Indices of the right-side outputs, set from a left partner under (anti)symmetry."""
    symmetric_partner: np.ndarray
    symmetric_sign: np.ndarray
    antisymmetric_partner: np.ndarray
    antisymmetric_sign: np.ndarray

    @property
    def size(self) -> int:
        return len(self.names)

    @property
    def free(self) -> np.ndarray:
        """The outputs an edge may drive under (anti)symmetry: the mid-line and the left side."""
        return np.setdiff1d(np.arange(self.size), self.right)

    def __reduce__(self) -> tuple[Any, tuple[str]]:
        """Pickled by name: a copy is the one layout of its actuation."""
        return layout_named, (self.actuation,)

    def follow(self, symmetry: str) -> tuple[np.ndarray, np.ndarray]:
        """(partners, signs) of the :attr:`right` outputs under ``"symmetric"`` or ``"antisymmetric"``."""
        if symmetry == "symmetric":
            return self.symmetric_partner, self.symmetric_sign
        return self.antisymmetric_partner, self.antisymmetric_sign


def _torque_layout() -> ActionLayout:
    right = np.array([i for i, name in enumerate(MOTOR_NAMES) if MIRROR_INDEX[i] != i and name.startswith("right_")])
    partner, sign = MIRROR_INDEX[right], MIRROR_SIGN[right]
    return ActionLayout("torque", MOTOR_NAMES, -1.0, right, partner, sign, partner, -sign)


def _muscle_layout() -> ActionLayout:
    right = np.array([m.index for m in MUSCLES if m.motor.startswith("right_")])
    mirror = MUSCLE_MIRROR_INDEX[right]
    antagonist = MUSCLE_ANTAGONIST_INDEX[mirror]
    ones = np.ones(len(right))
    return ActionLayout("muscle", MUSCLE_NAMES, 0.0, right, mirror, ones, antagonist, ones)


LAYOUTS: dict[str, ActionLayout] = {"torque": _torque_layout(), "muscle": _muscle_layout()}
"""Per ``actuation``, its :class:`ActionLayout`."""
TORQUE_LAYOUT = LAYOUTS["torque"]


def layout_named(actuation: Any) -> ActionLayout:
    """The layout of ``actuation`` (``"torque"`` or ``"muscle"``), or one line naming the accepted values."""
    if not isinstance(actuation, str) or actuation not in LAYOUTS:
        raise ValueError(f"actuation must be one of {', '.join(map(repr, LAYOUTS))}; got {actuation!r}")
    return LAYOUTS[actuation]


def layout_for(env_kwargs: Mapping[str, Any]) -> ActionLayout:
    """The layout of the body an env made with ``env_kwargs`` drives (its ``actuation``, default torque)."""
    return layout_named(env_kwargs.get("actuation", "torque"))
