"""The paper's measures (§2.4, §3), checked against cases computed by hand."""

import numpy as np
import pytest

from humanoid_crawl_env.tally import EpisodeTally, efficiency, step_energy


def test_zero_torque_costs_no_energy():
    assert step_energy(np.zeros(20), 1 / 240, 4) == 0.0


def test_constant_torque_energy_is_torque_times_time():
    # 20 motors at |50| N·m for 4 steps of 1/240 s: 20 * 50 * 4/240 = 16.666... N·m·s
    torques = np.array([50.0, -50.0] * 10)
    assert step_energy(torques, 1 / 240, 4) == pytest.approx(20 * 50 * 4 / 240)


def test_efficiency_is_distance_over_energy_plus_k():
    assert efficiency(3.0, 2000.0, 1000.0) == pytest.approx(1e-3)
    assert efficiency(0.0, 0.0, 1000.0) == 0.0


def test_distance_counts_from_the_centre_of_mass_at_start_time():
    tally = EpisodeTally(start_time=2.0, k=10.0)
    # before 2 s: the fall does not count
    assert tally.record(1.0, np.array([5.0, 5.0]), 1.0) == 0.0
    assert tally.distance == 0.0 and tally.start_point is None
    # at 2 s the start point is fixed
    assert tally.record(2.0, np.array([1.0, 1.0]), 1.0) == 0.0
    np.testing.assert_array_equal(tally.start_point, [1.0, 1.0])
    # a 3-4-5 triangle: 5 m of planar displacement, progress is the change
    assert tally.record(3.0, np.array([4.0, 5.0]), 1.0) == pytest.approx(5.0)
    assert tally.record(4.0, np.array([1.0, 2.0]), 1.0) == pytest.approx(-4.0)
    assert tally.distance == pytest.approx(1.0)
    assert tally.energy == 4.0
    assert tally.efficiency == pytest.approx(1.0 / 14.0)


def test_progress_sums_to_the_final_distance():
    rng = np.random.default_rng(0)
    tally = EpisodeTally(start_time=0.5)
    total = sum(tally.record(t / 10, rng.normal(size=2), 0.0) for t in range(1, 50))
    assert total == pytest.approx(tally.distance)
