"""The robot's topology as data: the names it generates for one trailer are today's, and a
chain of two gets the names of docs/model.md ("A chain of trailers")."""

from __future__ import annotations

from dataclasses import replace

import pytest

from ttwr_mj.core.contract import Observation
from ttwr_mj.core.errors import ParameterError
from ttwr_mj.core.params import DRIVEN_WHEELS, WHEELS, RobotParams
from ttwr_mj.core.topology import Topology, Trailer, Wheel
from ttwr_mj.core.trajectory import BASE_COLUMNS

ONE = RobotParams().topology
SMALL = Wheel(mass=1.0, radius=0.08, spin_inertia=0.004, yaw_inertia=0.002)
TWO = replace(ONE, trailers=(*ONE.trailers, Trailer(link_length=0.3, mu=0.2, mass=4.0,
                                                    yaw_inertia=0.01, wheel=SMALL,
                                                    track=0.3)))


def test_the_one_trailer_names_are_todays_literal_lists() -> None:
    observation = ("t", "s", "v", "omega", "phi", "beta", "x", "y", "theta", "x0", "y0",
                   "theta0", "path")
    columns = ("t", "x", "y", "theta", "x0", "y0", "theta0", "phi", "beta", "v", "omega", "s",
               "T_r", "T_l")
    wheels = ("tractor_right", "tractor_left", "trailer_right", "trailer_left")
    assert ONE.observation_fields() == observation
    assert Observation._fields == observation  # the literal class, held to its topology
    assert ONE.base_columns() == BASE_COLUMNS == columns
    assert ONE.wheels() == WHEELS == wheels
    assert DRIVEN_WHEELS == wheels[:2]


def test_a_chain_of_two_trailers_names_the_second_with_index_1() -> None:
    assert TWO.trailer_poses() == ("x0", "y0", "theta0", "x1", "y1", "theta1")
    assert TWO.hitches() == ("phi", "beta", "phi_1", "beta_1")
    assert TWO.observation_fields() == (
        "t", "s", "v", "omega", "phi", "beta", "phi_1", "beta_1", "x", "y", "theta",
        "x0", "y0", "theta0", "x1", "y1", "theta1", "path")
    assert TWO.base_columns() == (
        "t", "x", "y", "theta", "x0", "y0", "theta0", "x1", "y1", "theta1",
        "phi", "beta", "phi_1", "beta_1", "v", "omega", "s", "T_r", "T_l")
    assert TWO.wheels() == ("tractor_right", "tractor_left", "trailer_right", "trailer_left",
                            "trailer_1_right", "trailer_1_left")


def test_the_topology_of_robot_params_holds_its_values() -> None:
    robot = RobotParams(mu=0.3, link_length=0.4, trailer_mass=5.0, tractor_yaw_inertia=0.03)
    top = robot.topology
    wheel = Wheel(mass=robot.wheel_mass, radius=robot.wheel_radius,
                  spin_inertia=robot.wheel_spin_inertia, yaw_inertia=robot.wheel_yaw_inertia)
    assert (top.tractor.mass, top.tractor.yaw_inertia) == (robot.tractor_mass, 0.03)
    assert top.trailers == (Trailer(link_length=0.4, mu=0.3, mass=5.0,
                                    yaw_inertia=robot.trailer_yaw_inertia, wheel=wheel,
                                    track=robot.track),)
    assert (top.tractor.wheel, top.tractor.track) == (wheel, robot.track)


def test_each_wheel_belongs_to_its_own_axle() -> None:
    assert [TWO.axle(w).track for w in TWO.wheels()] == [0.2, 0.2, 0.2, 0.2, 0.3, 0.3]
    assert TWO.axle("trailer_1_left").wheel is SMALL
    assert TWO.axle("tractor_right") is TWO.tractor
    with pytest.raises(ParameterError, match=r"Topology\.wheel = 'trailer_2_left' is out of "
                                             r"range: must be one of tractor_right, "):
        TWO.axle("trailer_2_left")


def test_a_topology_without_a_trailer_is_refused_naming_the_field() -> None:
    with pytest.raises(ParameterError, match=r"Topology\.trailers = \(\) is out of range"):
        Topology(tractor=ONE.tractor, trailers=())


@pytest.mark.parametrize(("change", "message"), [
    (lambda t: replace(t, mu=1.0), r"Topology\.trailers\[1\]\.mu = 1\.0 is out of range: "
                                   r"must be < 1 \(mu = 1 - m"),
    (lambda t: replace(t, mu=float("nan")), r"Topology\.trailers\[1\]\.mu = nan must be a "
                                            r"finite number"),
    (lambda t: replace(t, link_length=0.0), r"Topology\.trailers\[1\]\.link_length = 0\.0 "
                                            r"is out of range: must be > 0"),
    (lambda t: replace(t, track=-0.1), r"Topology\.trailers\[1\]\.track = -0\.1 is out of "
                                       r"range: must be > 0"),
    (lambda t: replace(t, wheel=replace(SMALL, radius=0.0)),
     r"Topology\.trailers\[1\]\.wheel\.radius = 0\.0 is out of range: must be > 0"),
    (lambda t: replace(t, mass=2e6), r"Topology\.trailers\[1\]\.mass = 2000000\.0 is out of "
                                     r"range: its size must be at most 1e\+06"),
    (lambda t: replace(t, mu=-2e6), r"Topology\.trailers\[1\]\.mu = -2000000\.0 is out of "
                                    r"range: its size"),
    (lambda t: replace(t, wheel=0.1), r"Topology\.trailers\[1\]\.wheel = 0\.1 is not a Wheel"),
])
def test_a_bad_trailer_is_refused_naming_its_index(change, message) -> None:
    with pytest.raises(ParameterError, match=message) as err:
        replace(TWO, trailers=(TWO.trailers[0], change(TWO.trailers[1])))
    assert err.value.owner == "Topology" and err.value.field.startswith("trailers[1]")


def test_a_bad_tractor_or_a_body_of_the_wrong_kind_is_refused() -> None:
    with pytest.raises(ParameterError, match=r"Topology\.tractor\.wheel\.mass = -1\.0 is out"):
        replace(ONE, tractor=replace(ONE.tractor, wheel=replace(SMALL, mass=-1.0)))
    with pytest.raises(ParameterError, match=r"Topology\.trailers\[0\] = 3 is not a Trailer"):
        replace(ONE, trailers=(3,))
    with pytest.raises(ParameterError, match=r"Topology\.tractor = None is not a Tractor"):
        replace(ONE, tractor=None)
