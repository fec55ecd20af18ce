"""The held-out course suite of issue 48, item 5: the courses every controller is scored on.

:data:`COURSE_SUITE_SIZE` (20) courses of ``HumanoidCrawlNavigate-v0``'s drawn kind
(:func:`~.course.draw_course`'s defaults: 3 waypoints, legs of 1.5 to 3 m, turns of up to 90
degrees either way), course ``i`` drawn from reset seed :data:`COURSE_SUITE_SEED_BASE` + ``i``:
exactly the course the env draws for that seed on the paper's world (where the body draws
nothing before the course), and, given as explicit waypoints, the same course on any world.

**Held out.** The suite's seeds are 2,000,000,000 .. 2,000,000,019, a range no training and no
other evaluation of the harness reaches: every training seed (a run's seed, its environments'
seed + i, the K scenario seeds of each generation) is below 10^9
(``optimizers.common.trials.scenarios.TRAINING_SEED_LIMIT``); the final evaluation's, a
sweep's validation and the robustness suite's seeds lie in 10^9 .. 10^9 + 1.01 x 10^6
(``optimizers.common.trials.robustness``); ``humanoid-crawl library evolve`` draws no course
at all (it evolves on ``HumanoidCrawl-v0``'s directed objectives), and ``library follow``
takes the seeds it is given (0, 1, ... by default). After their first reset a trainer's
environments draw each later course from their own generator's stream (seeded below 10^9),
not from a seed. ``tests/test_course_suite.py`` checks these ranges against the harness's
constants, and that no course a navigation trainer's environments draw is a suite course.

**Versioned.** :data:`COURSE_SUITE_VERSION` names the suite (:data:`COURSE_SUITE_NAME`, in
every result file with the courses themselves); a change to the seeds, the size or the
drawing rule is a new version, and results of two versions are not compared.
"""

from __future__ import annotations

import hashlib
import json
from typing import Any

import numpy as np

from .course import DEFAULT_COURSE_WAYPOINTS, DEFAULT_LEG_METRES, DEFAULT_MAX_TURN_DEGREES, draw_course

COURSE_SUITE_VERSION = 1
"""The suite's version: 1, the 20 courses of seeds 2,000,000,000 + i by ``draw_course``'s defaults."""
COURSE_SUITE_NAME = f"held-out-courses-v{COURSE_SUITE_VERSION}"
"""The name result files give the suite."""
COURSE_SUITE_SIZE = 20
"""Courses in the suite (issue 48: "say 20 courses of 3 waypoints"): 60 waypoints, so one
waypoint is 1.7 points of the share reached; a share's 95 % binomial interval at 80 % is
+-10 points, narrow enough to tell the issue's 80 % goal from 60 %."""
COURSE_SUITE_SEED_BASE = 2_000_000_000
"""Course ``i``'s reset seed is this + ``i``: twice the harness's training-seed limit (10^9),
above every seed it trains or evaluates on (module docstring), and below 2^31, a seed every
engine and generator takes."""


def suite_seeds(size: int = COURSE_SUITE_SIZE) -> list[int]:
    """The reset seeds of the suite's first ``size`` courses (1 .. :data:`COURSE_SUITE_SIZE`)."""
    if isinstance(size, bool) or not isinstance(size, int) or not 1 <= size <= COURSE_SUITE_SIZE:
        raise ValueError(f"a course suite has 1 to {COURSE_SUITE_SIZE} courses; got {size!r}")
    return [COURSE_SUITE_SEED_BASE + i for i in range(size)]


def suite_course(index: int) -> np.ndarray:
    """Course ``index`` (0 .. 19) of the suite, ``(3, 2)`` m: :func:`~.course.draw_course` with
    its defaults from a generator of reset seed :data:`COURSE_SUITE_SEED_BASE` + ``index``
    (Gymnasium's ``np_random(seed)``: PCG64 of ``SeedSequence(seed)``)."""
    if isinstance(index, bool) or not isinstance(index, int) or not 0 <= index < COURSE_SUITE_SIZE:
        raise ValueError(f"course index must be an integer in 0..{COURSE_SUITE_SIZE - 1}; got {index!r}")
    rng = np.random.default_rng(COURSE_SUITE_SEED_BASE + index)
    return draw_course(rng, DEFAULT_COURSE_WAYPOINTS, DEFAULT_LEG_METRES, DEFAULT_MAX_TURN_DEGREES)


def course_suite(size: int = COURSE_SUITE_SIZE) -> list[tuple[int, np.ndarray]]:
    """The suite's first ``size`` courses, each with its reset seed: ``[(seed, (3, 2) m), ...]``."""
    return [(seed, suite_course(i)) for i, seed in enumerate(suite_seeds(size))]


def suite_record(size: int = COURSE_SUITE_SIZE) -> dict[str, Any]:
    """What a result file records of the suite: its name, version, size, seeds and courses, and
    a digest of the courses (sha256 of their JSON, rounded to the micrometre) that tells two
    builds' suites apart should ``draw_course`` ever change."""
    courses = [course.round(6).tolist() for _, course in course_suite(size)]
    digest = hashlib.sha256(json.dumps(courses).encode()).hexdigest()[:16]
    return {"name": COURSE_SUITE_NAME, "version": COURSE_SUITE_VERSION, "size": size,
            "seed_base": COURSE_SUITE_SEED_BASE, "courses": courses, "digest": digest}
