"""The onset of slip on the tyre plant, measured, against the Coulomb estimate.

The tyre plant's onset on a scenario is the friction at which the first wheel's force
reaches friction x load (its ``friction_use`` reaches 1: the brush law saturates, the whole
contact patch slides; ``docs/tyre.md``): the largest friction at which some wheel saturates
during the run. :func:`tyre_onset` brackets it with batched runs of the tyre plant over a
grid of floor frictions (recorded every control period, so that no peak falls between two
samples), narrowed ``rounds`` times, and sets it beside the Coulomb estimate of the
scenario's slip-free twin (:func:`ttwr_mj.core.coulomb.coulomb_estimate`, with the tyre
plant's static loads) and the tolerance of :func:`creep_tolerance`, within which the two
agree (``docs/tyre.md``, "Onset").
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ttwr_mj.core.coulomb import CoulombEstimate, coulomb_estimate
from ttwr_mj.core.errors import ParameterError
from ttwr_mj.core.params import WHEELS
from ttwr_mj.core.trajectory import Trajectory
from ttwr_mj.sim.engines import ANALYTIC, TYRE
from ttwr_mj.sim.run import run_batch, run_scenario
from ttwr_mj.sim.scenario import Scenario

#: A wheel counts as saturated at friction_use >= 1 - SATURATED (the brush law gives exactly
#: friction x load once the patch slides; rounding leaves 1e-16).
SATURATED = 1e-9
#: Samples of the path's curvature for its largest value (:func:`creep_tolerance`).
CURVATURE_SAMPLES = 10001


@dataclass(frozen=True)
class TyreOnset:
    """The tyre plant's onset on one scenario: the bracket [``low``, ``high``] of frictions
    (some wheel saturates at ``low``, none at ``high``), the Coulomb ``estimate`` (its
    ``mu_floor``), the relative ``tolerance`` of :func:`creep_tolerance` and the frictions
    run."""

    scenario: str
    low: float
    high: float
    estimate: CoulombEstimate
    tolerance: float
    runs: int

    @property
    def onset(self) -> float:
        """The bracket's midpoint."""
        return 0.5 * (self.low + self.high)

    @property
    def error(self) -> float:
        """|onset - estimate| / estimate: the relative difference from the Coulomb
        estimate."""
        return abs(self.onset - self.estimate.mu_floor) / self.estimate.mu_floor

    def summary(self) -> dict[str, Any]:
        return {"scenario": self.scenario, "onset": self.onset, "low": self.low,
                "high": self.high, "coulomb_estimate": self.estimate.mu_floor,
                "wheel": self.estimate.wheel, "relative_error": self.error,
                "tolerance": self.tolerance, "runs": self.runs}


def tyre_loads(scenario: Scenario) -> dict[str, float]:
    """The static normal load [N] of each wheel on the tyre plant (``docs/tyre.md``, "Normal
    loads")."""
    return TYRE.static_loads(scenario)


def creep_tolerance(scenario: Scenario, friction: float) -> float:
    """The relative tolerance of the tyre plant's onset against the Coulomb estimate
    (``docs/tyre.md``, "Onset"): two first-order effects of the tyres' creep below
    saturation, added. The slip the brush law reaches just before it saturates,
    3 friction N / C (over the wheels' loads N and the smaller stiffness C), turns the
    tyres' forces by that angle against the slip-free kinematics the estimate assumes; and
    the two wheels of an axle share its lateral slip velocity, so a linear tyre splits the
    axle's lateral force in proportion to 1 / |V_x| (inner and outer rolling speeds
    v (1 -+ d kappa / 2)), not in halves as the estimate does: by up to d kappa_max / 2 of
    it, kappa_max the path's largest curvature [1/m]."""
    tyre = scenario.settings_for(TYRE.name)
    stiffness = min(tyre.longitudinal_stiffness, tyre.cornering_stiffness)
    path = scenario.path
    curvature = float(np.abs(np.atleast_1d(path.curvature(
        np.linspace(0.0, path.length, CURVATURE_SAMPLES)))).max())
    return (3.0 * friction * max(tyre_loads(scenario).values()) / stiffness
            + 0.5 * scenario.robot.track * curvature)


def saturates(traj: Trajectory) -> bool:
    """Whether some wheel's force reached friction x load during the run."""
    use = np.column_stack([traj[f"friction_use_{w}"] for w in WHEELS])
    return bool(np.nanmax(use, initial=0.0) >= 1.0 - SATURATED)


def check_grid(points: int, rounds: int, span: float = 0.5) -> None:
    """Refuse a bracket :func:`tyre_onset` cannot make: ParameterError naming the value (and
    the option of ``ttwr-mj tyre`` that sets it) and its range."""
    for name, value, ok, valid in (("points", points, points >= 2, "an integer >= 2"),
                                   ("rounds", rounds, rounds >= 1, "an integer >= 1"),
                                   ("span", span, 0.0 < span < 1.0, "in (0, 1)")):
        if not ok:
            raise ParameterError(f"tyre_onset: {name} (--{name}) = {value!r} is out of range: "
                                 f"must be {valid}")


def tyre_onset(scenario: Scenario, *, points: int = 8, rounds: int = 2,
               span: float = 0.5) -> TyreOnset:
    """Bracket the tyre plant's onset on ``scenario`` (its floor friction is replaced; no
    ground patches): ``points`` frictions across [1 - span, 1 + span] x the Coulomb
    estimate, then ``rounds - 1`` times ``points`` frictions across the bracket found.

    Raises
    ------
    ParameterError
        A scenario with ground patches, ``points`` < 2, ``rounds`` < 1, ``span`` outside
        (0, 1), or an onset outside the first grid (none saturates at its lowest friction,
        or some wheel at its highest).
    """
    if scenario.ground.patches:
        raise ParameterError("has ground patches: the tyre onset is that of the floor",
                             owner="Scenario", field="ground.patches",
                             value=len(scenario.ground.patches), valid="none")
    check_grid(points, rounds, span)
    sc = replace(scenario, record_period=scenario.control_period)
    twin = run_scenario(sc, ANALYTIC.name)
    estimate = coulomb_estimate(sc.robot, twin, tyre_loads(sc))
    low, high = (1.0 - span) * estimate.mu_floor, (1.0 + span) * estimate.mu_floor
    runs = 0
    for k in range(rounds):
        grid = np.linspace(low, high, points)
        cases = [replace(sc, ground=replace(sc.ground, friction=float(f))) for f in grid]
        hit = [saturates(tr) for tr in run_batch(cases, TYRE.name)]
        runs += points
        if k == 0 and (not hit[0] or hit[-1]):
            raise ParameterError(
                f"tyre_onset({scenario.name!r}): the onset is outside the frictions "
                f"{low:.4g} to {high:.4g} ({1 - span:g} to {1 + span:g} x the Coulomb "
                f"estimate {estimate.mu_floor:.4g}): saturated at the lowest: {hit[0]}, at "
                f"the highest: {hit[-1]}")
        top = max(i for i, h in enumerate(hit) if h)  # the largest friction that saturates
        low, high = float(grid[top]), float(grid[top + 1])
    return TyreOnset(scenario=scenario.name, low=low, high=high, estimate=estimate,
                     tolerance=creep_tolerance(sc, estimate.mu_floor), runs=runs)
