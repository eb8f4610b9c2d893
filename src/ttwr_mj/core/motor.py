"""The drive of a driven wheel, as both plants apply it: the torque envelope of a
torque-controlled DC motor behind a gearbox, and the controller's torque allocations under it.

A current-controlled drive asks the motor for the current i = T / k (k = N K, the wheel-side
torque constant of :class:`~ttwr_mj.core.params.MotorParams`) and sets the terminal voltage
u = R i + k w to get it, w the wheel speed [rad/s] (back-EMF compensated). It delivers the
commanded wheel torque T exactly while

    |u| <= V        (supply):        -g V - b w <= T <= g V - b w,   g = k / R, b = k^2 / R
    |i| <= I_max    (current limit): |T| <= T_max = k I_max

and saturates outside: the voltage is clipped to +-V first (the torque-speed line of the
back-EMF), then the torque to +-T_max. This is MuJoCo's ``dcmotor`` actuator with a torque
feedforward input (``input="ff"``), ``controller`` Vmax = V and ``saturation`` = T_max,
evaluated at every physics step (models/README.md, step 14); the slip-free plant applies the
same :meth:`Envelope.apply` to its wheel speeds (v +- omega d / 2) / r at every Runge-Kutta
stage. Both clips are monotone, so the envelope is one interval [lo(w), hi(w)] of torques
(:meth:`Envelope.bounds`); above the no-load speed V / k even a positive command brakes.

Floats use plain ``min``/``max`` (the per-step path of the scalar plants and controller);
pass ``lib=numpy`` for arrays of cases.
"""

from __future__ import annotations

import math
from types import ModuleType
from typing import Any

import numpy as np

from ttwr_mj.core.params import MotorParams


def _minmax(lib: ModuleType) -> tuple[Any, Any]:
    return (np.minimum, np.maximum) if lib is np else (min, max)


class Envelope:
    """The torque envelope of one drive (:class:`MotorParams`), in wheel terms.

    Attributes
    ----------
    voltage_gain:
        g V = k V / R [N m]: the stall torque of the torque-speed line.
    slope:
        b = k^2 / R [N m s/rad]: how much torque the back-EMF takes per wheel rad/s.
    limit:
        T_max = k I_max [N m]: the current limit.
    """

    def __init__(self, motor: MotorParams) -> None:
        self.motor = motor
        k = motor.wheel_torque_constant
        self.voltage_gain = k * motor.voltage / motor.resistance
        self.slope = k * k / motor.resistance
        self.limit = motor.torque_limit

    def bounds(self, spin: Any, lib: ModuleType = math) -> tuple[Any, Any]:
        """(lo, hi) [N m]: the torques the drive can deliver at wheel speed ``spin``
        [rad/s]: the voltage interval -g V - b w .. g V - b w clipped to +-T_max."""
        low, high = _minmax(lib)
        back = self.slope * spin
        tm = self.limit
        return (low(high(-self.voltage_gain - back, -tm), tm),
                low(high(self.voltage_gain - back, -tm), tm))

    def apply(self, torque: Any, spin: Any, lib: ModuleType = math) -> Any:
        """The wheel torque [N m] the drive delivers when commanded ``torque`` at wheel speed
        ``spin`` [rad/s]: the command clipped to :meth:`bounds`."""
        low, high = _minmax(lib)
        lo, hi = self.bounds(spin, lib)
        return low(high(torque, lo), hi)

    def steering_first(self, torque_right: Any, torque_left: Any, spin_right: Any,
                       spin_left: Any, lib: ModuleType = math) -> tuple[Any, Any]:
        """Torques (T_r, T_l) [N m] inside both envelopes that keep the requested difference
        T_r - T_l (steering) before the sum T_r + T_l (speed).

        With the envelopes [lo_r, hi_r], [lo_l, hi_l] the feasible differences are
        [lo_r - hi_l, hi_r - lo_l]: the difference is clipped into that first; then the sum,
        into the sums that difference leaves, [max(2 lo_r - D, 2 lo_l + D), min(2 hi_r - D,
        2 hi_l + D)]. Inside both envelopes the request is returned unchanged; where only the
        sum is infeasible the difference is kept exactly.
        """
        low, high = _minmax(lib)
        lo_r, hi_r = self.bounds(spin_right, lib)
        lo_l, hi_l = self.bounds(spin_left, lib)
        diff = low(high(torque_right - torque_left, lo_r - hi_l), hi_r - lo_l)
        total = low(high(torque_right + torque_left,
                         high(2.0 * lo_r - diff, 2.0 * lo_l + diff)),
                    low(2.0 * hi_r - diff, 2.0 * hi_l + diff))
        right, left = 0.5 * (total + diff), 0.5 * (total - diff)
        # inside both envelopes: the request itself (not its rounded sum and difference)
        inside = ((lo_r <= torque_right) & (torque_right <= hi_r)
                  & (lo_l <= torque_left) & (torque_left <= hi_l))
        if lib is np:
            return np.where(inside, torque_right, right), np.where(inside, torque_left, left)
        return (torque_right, torque_left) if inside else (right, left)


def wheel_spins(v: Any, omega: Any, wheel_radius: Any, track: Any) -> tuple[Any, Any]:
    """Slip-free spin rates [rad/s] of the right and left driven wheels, (v +- omega d/2) / r
    (Eq. 5-6): the wheel speeds of the slip-free plant, and the controller's estimate."""
    half = 0.5 * track * omega
    return (v + half) / wheel_radius, (v - half) / wheel_radius
