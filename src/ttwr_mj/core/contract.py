"""The controller contract: what a controller sees (:class:`Observation`) and what it is
(:class:`TorqueController`). ``docs/controllers.md`` describes it for users.

A controller is any object with ``reset(scenario)`` and ``__call__(obs) -> (T_r, T_l)``: the
runners (:mod:`ttwr_mj.sim.loop`) call ``reset`` once before a run and the controller once
per control period, with the observation of the plant's current state, and hold the two
wheel torques it returns [N m] for the period (zero-order hold). The paper's controller
(:class:`ttwr_mj.core.paper_controller.PaperController`) and the position-feedback baseline
(:class:`ttwr_mj.core.tracking.PoseTracker`) implement it.

The observation is built by the plant once per control period (``Plant.advance`` returns
it), so it is a :class:`~typing.NamedTuple`: a frozen record whose fields read as fast as a
tuple's. The plants build it with ``tuple.__new__(Observation, fields)``, which skips the
keyword handling of the generated ``__new__`` (about half its cost, 0.2 us against 0.4 us).
"""

from __future__ import annotations

from collections import namedtuple
from functools import cache
from typing import Any, NamedTuple, Protocol, runtime_checkable

from ttwr_mj.core.curves import Curve
from ttwr_mj.core.topology import chain_observation_fields

__all__ = [
    "Observation",
    "TorqueController",
    "controller_name",
    "observation_type",
]


class Observation(NamedTuple):
    """The state a controller sees at one control period, in SI units and radians.

    The first five fields are the measurement of the paper's controller; P, Q and the yaws
    are those of ``trajectory.csv`` (the same values its row at this time holds). In a batch
    (:func:`ttwr_mj.sim.loop.run_batch_closed_loop`) a vectorised controller gets the fields
    as arrays of shape (N,), one value per slot; ``t`` is a float when the slots share a
    clock (their cases started together), an array (N,) of each slot's own time when the
    batch refills its slots (slot refill: a case starts when a slot frees).
    The fields are those the one-trailer robot's topology generates
    (:meth:`ttwr_mj.core.topology.Topology.observation_fields`; a test holds them equal): the
    class stays written out, for its types and docs. A chain of N > 1 trailers has the record
    of :func:`observation_type`, these fields and every further trailer's pose and hitch.

    Attributes
    ----------
    t:
        Time [s] since the start of the run.
    s:
        Arc length [m] travelled by P (integrated from the measured speed v: odometry).
    v:
        Speed of P along the tractor heading [m/s].
    omega:
        Tractor yaw rate [rad/s].
    phi:
        Hitch angle theta - theta0 [rad], wrapped into [-pi, pi].
    beta:
        Trailer steering angle [rad] (beta = mu phi on the slip-free plant, Eq. 4; on
        MuJoCo the direction of the link QP relative to the trailer heading).
    x, y:
        P, the midpoint of the tractor's axle [m], world frame.
    theta:
        Tractor yaw [rad], continuous (unwrapped).
    x0, y0:
        Q, the midpoint of the trailer's axle [m].
    theta0:
        Trailer yaw [rad], continuous.
    path:
        The target curve (:class:`~ttwr_mj.core.curves.Curve`: ``position(s)``,
        ``heading(s)``, ``curvature(s)``, ``length``, ``nearest(points) -> (distance, s)``),
        or None from a plant that was given none.
    """

    t: Any
    s: Any
    v: Any
    omega: Any
    phi: Any
    beta: Any
    x: Any
    y: Any
    theta: Any
    x0: Any
    y0: Any
    theta0: Any
    path: Curve | None


@cache
def observation_type(trailers: int) -> type:
    """The observation record of a robot with ``trailers`` trailers: :class:`Observation`
    for one, else a :func:`~collections.namedtuple` ``ChainObservation`` with the fields of
    :meth:`ttwr_mj.core.topology.Topology.observation_fields` (``phi_{k}``, ``beta_{k}``
    of hitch k >= 1, ``x{k}``, ``y{k}``, ``theta{k}`` of trailer k): the first trailer's
    fields keep their names, so a controller written for one trailer reads a chain's
    observation unchanged."""
    if trailers == 1:
        return Observation
    return namedtuple("ChainObservation", chain_observation_fields(trailers))


@runtime_checkable
class TorqueController(Protocol):
    """The contract every controller implements.

    Attributes
    ----------
    vectorised:
        Optional (default False). True when ``__call__`` accepts an observation whose fields
        are arrays of N cases and returns two arrays (N,): a batched run then calls one
        instance for all its cases. Otherwise a batched run builds one instance per case and
        calls each on its own case's scalar observation. A vectorised controller that also
        has ``restart(slot, scenario)`` (forget the run of slot ``slot`` only, its next case
        being ``scenario``'s) can drive a batch that refills its slots
        (:meth:`ttwr_mj.core.paper_controller.PaperController.restart`).
    """

    def reset(self, scenario: Any) -> None:
        """Start a new run of ``scenario`` (a :class:`ttwr_mj.sim.scenario.Scenario`: its
        ``path``, ``speed_target``, ``robot``, ``drive`` (the motors, or None), ``duration``
        and ``control_period``): forget everything of the last run."""
        ...

    def __call__(self, obs: Observation) -> tuple[Any, Any]:
        """The wheel torques (T_r, T_l) [N m] to hold until the next control period."""
        ...


def controller_name(controller: Any) -> str:
    """``module:ClassName`` of ``controller``'s class, the name errors give it (a class
    loaded from a file has the file as its module: ``FILE.py:ClassName``); a proxy that
    holds it as ``__wrapped__`` (:class:`ttwr_mj.sim.loader.Guarded`) is named by it."""
    while "__wrapped__" in getattr(controller, "__dict__", {}):
        controller = controller.__wrapped__
    cls = controller.__class__
    return f"{cls.__module__}:{cls.__qualname__}"
