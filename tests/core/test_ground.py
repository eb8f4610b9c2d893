"""Stories of the ground under a point (core/ground.py, GroundPatch): a rotated patch
contains exactly its rectangle, the later of two overlapping patches lies on top, the floor
is everywhere else, and bad patches are refused by name with the valid range."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ttwr_mj.core.errors import ParameterError
from ttwr_mj.core.ground import FLOOR, contains, friction_under, region_of
from ttwr_mj.core.params import GroundPatch


def test_a_rotated_patch_contains_its_rectangle_and_nothing_else():
    patch = GroundPatch(center=(1.0, 2.0), size=(2.0, 0.5), yaw=math.pi / 2, friction=0.1)
    # rotated by 90 deg: 2 m long along world y, 0.5 m wide along world x
    inside = np.array([[1.0, 2.0], [1.0, 2.99], [1.24, 1.01]])
    outside = np.array([[1.0, 3.01], [1.26, 2.0], [2.0, 2.0]])
    assert contains(patch, inside).all()
    assert not contains(patch, outside).any()


def test_the_later_of_two_overlapping_patches_lies_on_top():
    low = GroundPatch(center=(0.0, 0.0), size=(2.0, 2.0), friction=0.5)
    high = GroundPatch(center=(1.0, 0.0), size=(2.0, 2.0), friction=0.05)
    points = np.array([[-0.5, 0.0], [0.5, 0.0], [1.5, 0.0], [3.0, 0.0]])
    assert region_of([low, high], points).tolist() == [0, 1, 1, FLOOR]
    assert friction_under([low, high], 1.0, points).tolist() == [0.5, 0.05, 0.05, 1.0]
    assert region_of([high, low], points).tolist() == [1, 1, 0, FLOOR]  # order decides


def test_without_patches_the_floor_is_everywhere():
    points = np.zeros((3, 4, 2))
    assert (friction_under((), 0.7, points) == 0.7).all()


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"size": (0.0, 1.0)}, r"GroundPatch.size\[0\] = 0.0 is out of range: must be > 0"),
    ({"size": (1.0, -2.0)}, r"GroundPatch.size\[1\] = -2.0 is out of range: must be > 0"),
    ({"friction": 0.0}, r"GroundPatch.friction = 0.0 is out of range: must be >= 1e-05"),
    ({"friction": 5e-6}, r"GroundPatch.friction = 5e-06 is out of range: must be >= 1e-05 "
                         r"\(MuJoCo's smallest friction, mjMINMU"),
    ({"friction": math.nan}, "GroundPatch.friction = nan must be a finite number"),
    ({"center": (math.inf, 0.0)}, r"GroundPatch.center\[0\] = inf must be a finite number"),
    ({"center": (1.0,)}, r"GroundPatch.center = \(1.0,\) must be a pair \[x, y\] of numbers"),
    ({"yaw": math.nan}, "GroundPatch.yaw = nan must be a finite number"),
])
def test_bad_patches_are_refused_with_the_name_and_the_range(kwargs, message):
    args = {"center": (0.0, 0.0), "size": (1.0, 1.0), "friction": 0.1, **kwargs}
    with pytest.raises(ParameterError, match=message):
        GroundPatch(**args)
