"""The plant interface shared by the slip-free analytic plant and the MuJoCo plant.

A plant is a simulated robot advanced under the two wheel torques. The closed-loop runner
(:func:`ttwr_mj.simulate.run_closed_loop`) only uses this interface, so every script and
metric works on both plants.
"""

from __future__ import annotations

from typing import Any, Protocol

from .params import RobotParams
from .trajectory import Status


class Plant(Protocol):
    """A simulated TTWR.

    Attributes
    ----------
    robot:
        The robot parameters the plant was built from.
    control_period:
        Time [s] one :meth:`advance` call moves the plant forward (torques held constant).
    columns:
        Names of the values :meth:`row` returns: every column of
        :data:`ttwr_mj.trajectory.BASE_COLUMNS` except ``T_r`` and ``T_l``, then plant extras.
    """

    robot: RobotParams
    control_period: float
    columns: tuple[str, ...]

    def reset(self, x: float, y: float, theta: float, phi: float) -> None:
        """Place the robot at rest: P at (x, y) [m], tractor yaw theta, hitch angle phi [rad]."""
        ...

    def measure(self) -> tuple[float, float, float, float, float]:
        """Return what the controller sees: (t [s], s [m], v [m/s], omega [rad/s], phi [rad])."""
        ...

    def advance(self, torque_right: float, torque_left: float) -> None:
        """Hold the wheel torques T_r, T_l [N m] for one control period."""
        ...

    def row(self) -> list[float]:
        """The current sample, in the order of :attr:`columns`."""
        ...

    def failure(self) -> tuple[Status, str] | None:
        """None while the state is valid, else the status and a message (run must stop)."""
        ...

    def meta(self) -> dict[str, Any]:
        """Everything needed to reproduce the plant (parameters, settings, versions)."""
        ...
