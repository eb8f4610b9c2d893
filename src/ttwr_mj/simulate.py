"""The closed loop: one controller, any plant, one trajectory record."""

from __future__ import annotations

import math
import platform
from typing import Any

import numpy as np

from . import __version__
from .analytic_plant import AnalyticPlant
from .controller import Controller
from .errors import ParameterError
from .model import SlipFreeModel
from .plant import Plant
from .scenario import Scenario
from .trajectory import Status, Trajectory

ENGINES = ("analytic", "mujoco")


def versions() -> dict[str, str]:
    """Versions of the package, Python and the numerical libraries, for results metadata."""
    import control
    import mujoco
    import scipy

    return {
        "ttwr_mj": __version__,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "control": control.__version__,
        "mujoco": mujoco.__version__,
    }


def run_closed_loop(
    plant: Plant, controller: Controller, *, t_end: float, s_end: float, record_period: float,
    meta: dict[str, Any] | None = None,
) -> Trajectory:
    """Drive ``plant`` with ``controller`` until t_end [s] or arc length s_end [m].

    Samples are recorded every ``record_period`` (rounded to whole control periods) and at
    the last step. A plant failure (singularity, divergence) or a non-finite torque stops the
    run; the trajectory so far is returned with the status and the message.
    """
    n_record = max(1, round(record_period / plant.control_period))
    n_steps = math.ceil(t_end / plant.control_period - 1e-9)
    controller.reset()
    rows: list[list[float]] = []
    status, message = Status.OK, ""
    t, s, v, omega, phi = plant.measure()
    step = 0
    while True:
        torque_right, torque_left = controller(t, s, v, omega, phi)
        done = step >= n_steps or s >= s_end
        if step % n_record == 0 or done:
            rows.append([*plant.row(), torque_right, torque_left])
        if done:
            break
        if not (math.isfinite(torque_right) and math.isfinite(torque_left)):
            status = Status.DIVERGED
            message = f"t = {t:.4f} s: the controller returned non-finite torques"
            break
        plant.advance(torque_right, torque_left)
        failure = plant.failure()
        if failure is not None:
            status, message = failure
            last = plant.row()
            if all(math.isfinite(x) for x in last):
                rows.append([*last, torque_right, torque_left])
            break
        t, s, v, omega, phi = plant.measure()
        step += 1
    columns = [*plant.columns, "T_r", "T_l"]
    table = np.array(rows, dtype=float).reshape(len(rows), len(columns))
    data = {name: table[:, i].copy() for i, name in enumerate(columns)}
    return Trajectory(data=data, meta=dict(meta or {}), status=status, message=message)


def make_plant(scenario: Scenario, engine: str) -> Plant:
    """The plant of ``engine`` ('analytic' or 'mujoco') for the scenario's robot."""
    if engine == "analytic":
        return AnalyticPlant(scenario.robot, control_period=scenario.control_period)
    if engine == "mujoco":
        from .mujoco_plant import MujocoPlant

        settings = scenario.mujoco
        if not math.isclose(settings.control_period, scenario.control_period, rel_tol=1e-9):
            raise ParameterError(
                f"Scenario.control_period = {scenario.control_period!r} s differs from the "
                f"MuJoCo control period timestep * control_substeps = "
                f"{settings.control_period!r} s"
            )
        return MujocoPlant(scenario.robot, settings)
    raise ParameterError(f"engine = {engine!r} is not one of {', '.join(ENGINES)}")


def make_controller(scenario: Scenario, model: SlipFreeModel | None = None) -> Controller:
    """The paper's controller for the scenario, computed from the slip-free model of its robot
    (or from ``model``, e.g. a :meth:`SlipFreeModel.batch` model for many robots at once)."""
    return Controller(
        model or SlipFreeModel(scenario.robot), scenario.path, scenario.speed_target,
        scenario.controller, target=scenario.target, disturbance=scenario.disturbance,
        horizon=scenario.duration,
    )


def run_scenario(
    scenario: Scenario, engine: str = "analytic", *, plant: Plant | None = None,
    t_end: float | None = None,
) -> Trajectory:
    """Run the scenario on one plant and return its trajectory (with full metadata).

    ``plant`` replaces the plant of ``engine`` (e.g. a wrapper that records frames), and
    ``t_end`` [s] the scenario's time limit (the controller's preview still spans the
    scenario's duration).
    """
    plant = plant or make_plant(scenario, engine)
    controller = make_controller(scenario)
    x, y, heading = scenario.path.start_pose()
    plant.reset(x, y, heading, scenario.phi0)
    meta = {
        "engine": engine,
        "scenario": scenario.describe(),
        "plant": plant.meta(),
        "versions": versions(),
    }
    return run_closed_loop(
        plant, controller, t_end=scenario.duration if t_end is None else t_end,
        s_end=scenario.path.length,
        record_period=scenario.record_period, meta=meta,
    )
