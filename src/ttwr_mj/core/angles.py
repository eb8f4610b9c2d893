"""Angles: the one wrap, the one atan2 and the one yaw-from-quaternion of the package, each with
a float form (plain :mod:`math`, for per-step code) and a numpy form (elementwise, for batches)
that give bit-identical results on every machine; and :func:`nearest_branch`, the floor form
of the wrap that the curves' headings and the Gymnasium observation are computed with.

numpy's own ``np.arctan2`` is not the float form's ``math.atan2`` everywhere: on a CPU with
AVX-512 it takes a vectorised path whose results differ from the C library's by 1 ulp for
about 1 in 14 random arguments with numpy 2.4 (1 in 3, up to 2 ulp, with numpy 1.26; seen on
an AMD EPYC with AVX-512, where a single element took the C library's path). So
:func:`atan2_array` calls ``math.atan2`` for every element: an observation is then its
recorded row bit for bit on any CPU.
"""

from __future__ import annotations

import math

import numpy as np

TWO_PI = 2.0 * math.pi


def wrap(angle: float) -> float:
    """``angle`` [rad] wrapped into [-pi, pi]: the IEEE remainder by 2 pi."""
    return math.remainder(angle, TWO_PI)


def wrap_array(angle: np.ndarray) -> np.ndarray:
    """:func:`wrap` elementwise, bit-identical to ``math.remainder(x, 2 pi)``.

    ``np.fmod`` is exact (truncated quotient); shifting a result in (pi, 2 pi) by 2 pi is
    exact too (Sterbenz), which turns it into the round-to-nearest remainder in [-pi, pi].
    """
    r = np.fmod(angle, TWO_PI)
    if np.abs(r).max(initial=0.0) > math.pi:  # rare: only where an angle crosses +-pi
        r = np.where(r > math.pi, r - TWO_PI, r)
        r = np.where(r < -math.pi, r + TWO_PI, r)
    return r


def nearest_branch(angle: np.ndarray, reference: np.ndarray | float = 0.0) -> np.ndarray:
    """``angle + 2 pi k`` nearest ``reference`` (elementwise), in [reference - pi,
    reference + pi): ``reference + (remainder(angle - reference + pi, 2 pi) - pi)`` with the
    floor remainder; with ``reference = 0`` the wrap of an error into [-pi, pi).

    Not :func:`wrap_array` of ``angle - reference``: adding and taking off pi rounds the
    difference to the spacing of doubles near pi (2.2e-16 at most), and the recorded results
    (:meth:`ttwr_mj.core.curves.Curve.heading`) were computed this way.
    """
    return reference + (np.remainder(angle - reference + math.pi, TWO_PI) - math.pi)


def atan2_array(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``math.atan2`` elementwise (arrays that broadcast; a float array of their shape):
    bit-identical to the float form on every CPU, unlike ``np.arctan2`` (module notes).

    The elements go through ``math.atan2`` as Python floats (``map`` over the arrays'
    ``tolist``, read back by ``np.fromiter``): a fifth faster than ``np.frompyfunc``, whose
    object array is converted back to floats, on the arrays of a batch (64 elements).
    """
    y, x = np.asarray(y, dtype=float), np.asarray(x, dtype=float)
    if y.shape != x.shape:
        y, x = np.broadcast_arrays(y, x)
    return np.fromiter(map(math.atan2, y.ravel().tolist(), x.ravel().tolist()), float,
                       count=y.size).reshape(y.shape)


def yaw(qw: float, qx: float, qy: float, qz: float) -> float:
    """Heading [rad] of a body's x axis projected on the floor, from its unit quaternion
    (w, x, y, z)."""
    return math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))


def yaw_array(qw: np.ndarray, qx: np.ndarray, qy: np.ndarray, qz: np.ndarray) -> np.ndarray:
    """:func:`yaw` elementwise (arrays of one shape)."""
    return atan2_array(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
