"""Stories of the drive of a driven wheel (core/motor.py, MotorParams): inside its envelope
it delivers the commanded torque exactly, outside it saturates on the current limit and on the
torque-speed line of the back-EMF, the float and the array paths agree, the steering-first
allocation keeps the torque difference, and bad motor parameters are refused by name."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ttwr_mj.core.errors import ParameterError
from ttwr_mj.core.motor import Envelope, wheel_spins
from ttwr_mj.core.params import MotorParams

MOTOR = MotorParams()
ENV = Envelope(MOTOR)


def test_the_default_drive_has_the_documented_wheel_side_numbers():
    # k = N K = 30 x 0.025 = 0.75 N m/A; T_max = k I_max = 2.55 N m; w0 = V / k = 32 rad/s
    assert MOTOR.wheel_torque_constant == pytest.approx(0.75, rel=1e-15)
    assert MOTOR.torque_limit == pytest.approx(2.55, rel=1e-15)
    assert MOTOR.no_load_speed == pytest.approx(32.0, rel=1e-15)
    assert MOTOR.stall_torque == pytest.approx(60.0, rel=1e-15)
    # full torque up to (V - T_max R / k) / k = (24 - 1.02) / 0.75 = 30.64 rad/s
    lo, hi = ENV.bounds(30.64)
    assert hi == pytest.approx(2.55, abs=1e-12) and lo == -2.55


@pytest.mark.parametrize("spin", [-20.0, 0.0, 10.0, 25.0])
@pytest.mark.parametrize("torque", [-2.0, -0.3, 0.0, 1.1, 2.5])
def test_inside_the_envelope_the_commanded_torque_is_delivered_exactly(torque, spin):
    assert ENV.apply(torque, spin) == torque


def test_the_current_limit_clips_at_low_speed_and_the_voltage_line_above_it():
    assert ENV.apply(10.0, 0.0) == 2.55 and ENV.apply(-10.0, 0.0) == -2.55
    # the line T = k (V - k w) / R at 31.5 rad/s: 0.75 (24 - 23.625) / 0.3 = 0.9375 N m
    assert ENV.apply(10.0, 31.5) == pytest.approx(0.9375, rel=1e-12)
    assert ENV.apply(-10.0, 31.5) == -2.55  # braking: the current limit
    assert ENV.apply(0.0, 32.0) == pytest.approx(0.0, abs=1e-12)  # no-load speed
    # above the no-load speed even full positive voltage brakes: k (V - k w) / R < 0
    assert ENV.apply(2.0, 33.0) == pytest.approx(0.75 * (24.0 - 24.75) / 0.3, rel=1e-12)
    # far above, the current limit again
    assert ENV.apply(2.0, 60.0) == -2.55


def test_floats_and_arrays_give_the_same_torques():
    rng = np.random.default_rng(3)
    torque, spin = rng.uniform(-8, 8, 400), rng.uniform(-45, 45, 400)
    arr = ENV.apply(torque, spin, np)
    assert arr.tolist() == [ENV.apply(t, w) for t, w in zip(torque.tolist(), spin.tolist(),
                                                            strict=True)]
    right, left = ENV.steering_first(torque, torque[::-1], spin, spin[::-1], np)
    pairs = [ENV.steering_first(a, b, c, d) for a, b, c, d in
             zip(torque.tolist(), torque[::-1].tolist(), spin.tolist(), spin[::-1].tolist(),
                 strict=True)]
    assert right.tolist() == [p[0] for p in pairs] and left.tolist() == [p[1] for p in pairs]


def test_steering_first_keeps_the_difference_and_gives_up_the_sum():
    # both asked for much more than the limit, with a difference of 1 N m
    right, left = ENV.steering_first(100.0, 99.0, 0.0, 0.0)
    assert right - left == pytest.approx(1.0, abs=1e-12)
    assert right == pytest.approx(2.55) and left == pytest.approx(1.55)
    # the per-wheel clip would have left no difference at all
    assert ENV.apply(100.0, 0.0) - ENV.apply(99.0, 0.0) == 0.0
    # a difference larger than feasible is clipped to the largest one, sum then 0
    right, left = ENV.steering_first(50.0, -60.0, 0.0, 0.0)
    assert (right, left) == pytest.approx((2.55, -2.55))
    # inside both envelopes nothing changes
    assert ENV.steering_first(1.0, -0.5, 5.0, 3.0) == (1.0, -0.5)


def test_steering_first_stays_inside_both_envelopes():
    rng = np.random.default_rng(5)
    for _ in range(500):
        tr, tl = rng.uniform(-20, 20, 2)
        sr, sl = rng.uniform(-40, 40, 2)
        r, l_ = ENV.steering_first(tr, tl, sr, sl)
        for t, s in ((r, sr), (l_, sl)):
            lo, hi = ENV.bounds(s)
            assert lo - 1e-12 <= t <= hi + 1e-12


def test_slip_free_wheel_spins_follow_eq_5_and_6():
    right, left = wheel_spins(1.0, 2.0, 0.1, 0.2)  # (v +- omega d/2) / r
    assert (right, left) == pytest.approx((12.0, 8.0))


@pytest.mark.parametrize(("field", "value", "message"), [
    ("voltage", 0.0, "MotorParams.voltage = 0.0 is out of range: must be > 0"),
    ("resistance", -0.3, "MotorParams.resistance = -0.3 is out of range: must be > 0"),
    ("current_limit", math.nan, "MotorParams.current_limit = nan must be a finite number"),
    ("gear_ratio", math.inf, "MotorParams.gear_ratio = inf must be a finite number"),
    ("torque_constant", True, "MotorParams.torque_constant = True must be a finite number"),
])
def test_bad_motor_parameters_are_refused_with_the_name_and_the_range(field, value, message):
    with pytest.raises(ParameterError, match=f"^{message.replace('(', '[(]')}"):
        MotorParams(**{field: value})
