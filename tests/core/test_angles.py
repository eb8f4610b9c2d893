"""The numpy forms of the angle functions are their float forms elementwise, bit for bit: what
lets an observation be its recorded row and a batched case its run alone on any CPU (numpy's
own arctan2 rounds differently from the C library's on AVX-512 machines)."""

from __future__ import annotations

import math

import numpy as np

from ttwr_mj.core.angles import atan2_array, wrap, wrap_array, yaw, yaw_array

RNG = np.random.default_rng(28)


def test_atan2_array_is_math_atan2_bit_for_bit() -> None:
    y, x = RNG.normal(size=(2, 20_000)) * 10.0 ** RNG.integers(-8, 8, size=(2, 20_000))
    special = np.array([0.0, -0.0, 1.0, -1.0, math.inf, -math.inf])
    y = np.concatenate([y, np.repeat(special, 6)])
    x = np.concatenate([x, np.tile(special, 6)])
    got = atan2_array(y, x)
    want = np.array([math.atan2(a, b) for a, b in zip(y.tolist(), x.tolist(), strict=True)])
    assert got.dtype == np.float64 and got.shape == y.shape
    assert got.tobytes() == want.tobytes()  # signed zeros included
    # broadcasting, and arrays of any shape
    assert atan2_array(np.ones((2, 3)), np.array([1.0, -1.0, 0.0])).shape == (2, 3)


def test_yaw_and_wrap_arrays_are_their_float_forms_bit_for_bit() -> None:
    q = RNG.normal(size=(4, 20_000))
    q /= np.linalg.norm(q, axis=0)
    want = [yaw(*quat) for quat in q.T.tolist()]
    assert yaw_array(*q).tolist() == want
    angles = RNG.uniform(-40.0, 40.0, size=20_000)
    assert wrap_array(angles).tolist() == [wrap(a) for a in angles.tolist()]
