"""Chains of trailers (``ttwr-mj bench --only chain``): the cost of one control period against
the number of trailers N on the slip-free plant of a chain and on the MuJoCo model of a chain,
with a straight line fitted to each.

The train is today's robot with N copies of its trailer at mu = 1/2 (``RobotParams().topology``
extended), driven straight ahead from rest by constant torques, with the cycloid preset's
control period, drives, MuJoCo settings and ground (every benchmark's model,
:func:`ttwr_mj.bench.report.settings`). The torques are those of the slip-free torque map
(:meth:`ttwr_mj.core.chain.ChainModel.torques`) for the same acceleration :data:`ACCEL` at
every N, so every train makes the same motion: from rest to 0.5 m/s over the full run's 2 s,
the drives not binding (the mass grows with N, and so do the torques).
"""

from __future__ import annotations

import statistics
from dataclasses import replace
from typing import Any

import numpy as np
from scipy import stats

from ttwr_mj.bench.report import timed
from ttwr_mj.core.chain import ChainModel
from ttwr_mj.core.params import RobotParams
from ttwr_mj.core.topology import Topology
from ttwr_mj.plants.analytic import ChainPlant
from ttwr_mj.plants.mujoco.chain import MujocoChainPlant
from ttwr_mj.sim.config import preset
from ttwr_mj.sim.engines import check_scenario

__all__ = ["ACCEL", "MU", "TrainRuns", "fit", "measure", "train_topology"]

#: The gear of every trailer: at 1/2 each trailer rides on the tractor's path (Theorem 1).
MU = 0.5
#: [m/s^2] The acceleration of every train from rest: 0.5 m/s after the full run's 2 s.
ACCEL = 0.25


def train_topology(n: int) -> Topology:
    """Today's robot pulling ``n`` copies of its trailer, each with the gear :data:`MU`."""
    today = RobotParams().topology
    return replace(today, trailers=(replace(today.trailers[0], mu=MU),) * n)


def fit(trailers: list[int], costs: list[float]) -> dict[str, Any]:
    """The least-squares line cost = intercept + slope N through ``costs`` [us] at
    ``trailers``: ``intercept_us``, ``slope_us`` (per trailer), their 95 % intervals
    (``*_ci95_us``, [low, high]: the estimate -+ Student's t of n - 2 degrees of freedom times
    its standard error) and ``max_rel_residual``, max |cost - line| / cost."""
    line = stats.linregress(trailers, costs)
    t95 = float(stats.t.ppf(0.975, len(trailers) - 2))
    residuals = np.asarray(costs) - (line.intercept + line.slope * np.asarray(trailers))
    return {
        "intercept_us": float(line.intercept), "slope_us": float(line.slope),
        "intercept_ci95_us": [float(line.intercept - t95 * line.intercept_stderr),
                              float(line.intercept + t95 * line.intercept_stderr)],
        "slope_ci95_us": [float(line.slope - t95 * line.stderr),
                          float(line.slope + t95 * line.stderr)],
        "max_rel_residual": float(np.max(np.abs(residuals) / np.asarray(costs))),
    }


class TrainRuns:
    """The two timed runs of the train of ``n`` trailers, each ``steps`` control periods from
    rest, on the plants the engines build for a train
    (:class:`~ttwr_mj.plants.analytic.ChainPlant` and
    :class:`~ttwr_mj.plants.mujoco.chain.MujocoChainPlant`), at every n, one included (the
    engines run one trailer on the one-trailer plants, whose cost the ``analytic`` and
    ``mujoco`` benchmarks measure): :meth:`reset` (not timed), then :meth:`analytic` and
    :meth:`mujoco`."""

    def __init__(self, n: int, steps: int) -> None:
        sc = preset("cycloid")
        topology = train_topology(n)
        train = replace(sc, robot=replace(sc.robot, mu=MU), trailers=topology.trailers[1:])
        self.n, self.steps = n, steps
        self.torques = ChainModel(topology).torques([0.0] * n, 0.0, 0.0, ACCEL, 0.0)
        check_scenario(train, "mujoco")
        self.plants = {
            "analytic": ChainPlant(train.topology, control_period=train.control_period,
                                   motor=train.drive),
            "mujoco": MujocoChainPlant(train.robot, train.trailers, train.mujoco,
                                       motor=train.drive, ground=train.ground)}

    def reset(self) -> None:
        """Both plants at rest, straight (MuJoCo settled on its contacts)."""
        for plant in self.plants.values():
            plant.reset(0.0, 0.0, 0.0, 0.0)

    def _run(self, engine: str) -> None:
        plant, (tr, tl) = self.plants[engine], self.torques
        advance = plant.advance
        for _ in range(self.steps):
            advance(tr, tl)
        if plant.failure() is not None:
            raise RuntimeError(f"bench chain: the {engine} train of {self.n} trailers "
                               f"failed: {plant.failure()}")

    def analytic(self) -> None:
        """``steps`` calls of the slip-free train's ``advance`` (each returns the new
        observation)."""
        self._run("analytic")

    def mujoco(self) -> None:
        """``steps`` calls of the MuJoCo train's ``advance``: its physics steps, its reading
        of every trailer and the observation."""
        self._run("mujoco")


def measure(quick: bool) -> dict[str, Any]:
    """The cost of one control period [us] of a train of N = 1 .. 8 trailers (1, 2, 4 with
    ``quick``) on both plants, from runs of 1000 control periods (2 s; 250 with ``quick``):
    ``chain_analytic_us_per_step`` and ``chain_mujoco_us_per_step``, by N. Timed in
    interleaved rounds (9, 2 with ``quick``: each round every N on both plants, one run
    each; this machine's speed drifts within minutes, and a drift over a sweep of N in
    order would tilt the line), the median of the rounds per N. Each plant's line cost =
    intercept + slope N (:func:`fit`): ``chain_{plant}_intercept_us``,
    ``chain_{plant}_slope_us`` [us per trailer], their 95 % intervals and
    ``chain_{plant}_max_rel_residual``."""
    trailers = [1, 2, 4] if quick else list(range(1, 9))
    steps, rounds = (250, 2) if quick else (1000, 9)
    runs = [TrainRuns(n, steps) for n in trailers]
    times: dict[str, list[list[float]]] = {"analytic": [[] for _ in runs],
                                           "mujoco": [[] for _ in runs]}
    for _ in range(rounds):
        for i, run in enumerate(runs):
            run.reset()
            times["analytic"][i].append(timed(run.analytic, 1)[0])
            times["mujoco"][i].append(timed(run.mujoco, 1)[0])
    out: dict[str, Any] = {"chain_trailers": trailers, "chain_steps": steps,
                           "chain_rounds": rounds}
    for plant, seconds in times.items():
        costs = [statistics.median(s) / steps * 1e6 for s in seconds]
        out[f"chain_{plant}_us_per_step"] = {str(n): c for n, c in zip(trailers, costs,
                                                                      strict=True)}
        out.update({f"chain_{plant}_{key}": value
                    for key, value in fit(trailers, costs).items()})
    return out
