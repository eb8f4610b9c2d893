"""A train of N trailers in all from any scenario (``Scenario.with_trailer_count``, what
``ttwr-mj render --trailers`` and the Gymnasium environment's ``trailers`` make): the
scenario's further trailers cut to N - 1, or extended by copies of the robot's own trailer;
anything but an integer >= 1 refused, naming it."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import pytest

from ttwr_mj.core.errors import ParameterError
from ttwr_mj.sim.config import load_scenario, preset, scenario_file

#: A scenario file's train: the cycloid with two further trailers of their own lengths.
TRAIN = """
[[trailers]]
link_length = 0.3

[[trailers]]
link_length = 0.4
mu = 0.25
"""


@pytest.fixture
def train(tmp_path: Path):
    file = tmp_path / "train.toml"
    file.write_text(scenario_file("cycloid").read_text() + TRAIN)
    return load_scenario(file)


def test_a_count_cuts_the_scenarios_trailers_or_extends_them_with_the_robots_own(train):
    own = train.robot.topology.trailers[0]
    assert [t.link_length for t in train.topology.trailers] == [0.2, 0.3, 0.4]
    assert train.with_trailer_count(3) == train  # as it stands
    assert train.with_trailer_count(1).trailers == ()  # the robot and its own trailer
    assert train.with_trailer_count(1).topology == train.robot.topology
    assert [t.link_length for t in train.with_trailer_count(2).topology.trailers] == [0.2, 0.3]
    longer = train.with_trailer_count(5).topology.trailers
    assert longer[:3] == train.topology.trailers and longer[3:] == (own, own)
    cycloid = preset("cycloid")
    assert cycloid.with_trailer_count(1) == cycloid
    mu = replace(cycloid, robot=replace(cycloid.robot, mu=0.4)).with_trailer_count(3)
    assert [t.mu for t in mu.topology.trailers] == [0.4, 0.4, 0.4]  # copies of its own


@pytest.mark.parametrize("count", [0, -1, 2.0, True, "3"])
def test_a_count_that_is_not_an_integer_of_at_least_one_is_refused_naming_it(count):
    with pytest.raises(ParameterError, match=rf"Scenario\('cycloid'\)\.trailers = "
                                             rf"{count!r} is out of range: must be an integer "
                                             r">= 1 \(the trailers in all, 1: the robot's own\)"):
        preset("cycloid").with_trailer_count(count)
