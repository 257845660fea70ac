"""A segment of several bodies: its inertia about the common centre (model/properties.py)."""

from __future__ import annotations

import numpy as np
import pytest

from armimpedance.model.properties import _composite


def test_two_bodies_compose_by_the_parallel_axis_theorem() -> None:
    small = 1e-4 * np.eye(3)  # kg·m², each body's own, about its centre
    parts = [(1.0, np.array([0.0, 0.0, 0.0]), small), (3.0, np.array([0.2, 0.0, 0.0]), small)]
    mass, moments = _composite(parts)
    assert mass == 4.0
    # common centre at x = 0.15 m: 1·0.15² + 3·0.05² = 0.03 kg·m² about y and z, none about x
    assert moments == pytest.approx((0.03 + 2e-4, 0.03 + 2e-4, 2e-4))
    rot = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # a turned body
    oblong = np.diag([1e-3, 2e-4, 2e-4])
    _, turned = _composite([(1.0, np.zeros(3), rot @ oblong @ rot.T)])
    assert turned == pytest.approx((1e-3, 2e-4, 2e-4))
