"""Where the slip-free regime of Assumption 1 ends, computed: the cases of a friction x
speed sweep on MuJoCo and the numbers each case reports.

A case is one paper scenario (``cycloid``, ``polynomial``, ``circle``, or a scenario file) at
a speed scale kappa (:attr:`Scenario.speed_scale`) with a ground friction coefficient
(optionally with mu, the link length a and the actuator overridden). It runs on the MuJoCo
plant, batched with the other frictions of its scenario and speed scale
(:func:`ttwr_mj.sim.run.run_batch`), and is compared with its *analytic twin*: the same
scenario on the slip-free plant (with the same drives: both saturate alike), recorded every
control period, which also gives the Coulomb estimate of the onset
(:func:`ttwr_mj.core.coulomb.coulomb_estimate`) and the predicted slip floor. The verdicts
(slip-free or not, the onset) are :mod:`ttwr_mj.studies.friction.onset`.

A *patch-friction sweep* (``patch_frictions``) varies the friction of the scenario's ground
patches instead of the floor's (every patch gets the case's value; the floor keeps the
scenario's): its cases record ``swept = "patch_friction"`` and the onset is then that of the
patches.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from ttwr_mj.core.coulomb import CoulombEstimate, chain_estimate, coulomb_estimate
from ttwr_mj.core.errors import ParameterError
from ttwr_mj.core.metrics import contact_metrics, cross_track, deviation
from ttwr_mj.core.params import WHEELS, RobotParams
from ttwr_mj.core.regime import slip_summary
from ttwr_mj.core.topology import Trailer, require_trailer_count
from ttwr_mj.core.trajectory import APPLIED_COLUMNS, SPIN_COLUMNS, Trajectory
from ttwr_mj.jobs.cases import MAX_CASES, Outcome, Sweep, batch_slots, deadline
from ttwr_mj.sim.config import named_scenario
from ttwr_mj.sim.engines import ANALYTIC, MUJOCO, check_scenario
from ttwr_mj.sim.engines import get as get_engine
from ttwr_mj.sim.loader import from_spec, with_limit
from ttwr_mj.sim.run import run_batch, run_scenario
from ttwr_mj.sim.scenario import Scenario
from ttwr_mj.studies.ensemble import perturbation

#: The default grid of ``ttwr-mj sweep``.
DEFAULT_FRICTIONS = tuple(float(f"{f:.4g}") for f in np.geomspace(0.01, 1.5, 18))
DEFAULT_SPEED_SCALES = (0.5, 1.0, 2.0, 3.0)
#: Cases that differ only in the swept friction share these (and the friction not swept)
#: and run as one MuJoCo batch.
GROUP_FIELDS = ("scenario", "speed_scale", "mu", "link", "t_end", "actuator", "rung")


def case_scenario(scenario: str, friction: float | None, speed_scale: float, *,
                  mu: float | None = None, link: float | None = None,
                  t_end: float | None = None, actuator: str | None = None,
                  patch_friction: float | None = None, controller: str | None = None,
                  controller_limit: float | None = None,
                  settings: Mapping[str, Any] | None = None,
                  engine: str = MUJOCO.name, trailers: int | None = None) -> Scenario:
    """The preset ``scenario`` (or the scenario file of that path, ``*.toml``) with the
    friction (None: the scenario's), speed scale and the given overrides; ``trailers`` N
    makes the robot a train of N copies of its trailer (:func:`train`; None: the scenario's
    own, a file's ``[[trailers]]`` included); ``patch_friction``
    replaces the friction of every ground patch, ``controller`` (``--controller``,
    :func:`~ttwr_mj.sim.loader.from_spec`) the scenario's controller, and
    ``controller_limit`` (``--controller-limit``) limits each call of a user's controller.
    The case runs on ``engine`` (a registered engine with contacts), whose settings
    ``settings`` overrides; the control period is MuJoCo's on every engine.

    Raises
    ------
    ParameterError
        Unknown scenario, friction below MuJoCo's smallest, speed scale not > 0, mu >= 1,
        link <= 0, t_end <= 0, an unknown actuator, a patch friction without patches, a
        train count below 1 or given for a file with its own ``[[trailers]]``, a
        robot the engine cannot run (:func:`~ttwr_mj.sim.engines.check_scenario`), an engine
        without contacts or a setting that is not the engine's.
    ConfigError
        A bad scenario file or controller.
    """
    sc = named_scenario(scenario)
    robot = sc.robot
    if mu is not None:
        robot = replace(robot, mu=mu)
    if link is not None:
        robot = replace(robot, link_length=link)
    changes: dict[str, Any] = {"robot": robot, "speed_scale": speed_scale}
    if trailers is not None:
        changes["trailers"] = train(sc, robot, trailers)
    plant = get_engine(engine)
    if not plant.capabilities.contacts or plant.settings_type is None:
        raise ParameterError(f"engine = {engine!r} is out of range: a friction sweep runs on "
                             "an engine with contacts and settings")
    try:
        own = replace(sc.settings_for(engine), **(settings or {}))
    except TypeError as exc:
        raise ParameterError(f"settings = {dict(settings or {})!r}: not settings of the "
                             f"{engine} engine ({exc})") from None
    changes["settings"] = {**sc.settings, engine: own}
    changes["control_period"] = changes["settings"].get(MUJOCO.name, sc.mujoco).control_period
    ground = sc.ground if friction is None else replace(sc.ground, friction=friction)
    if t_end is not None:
        changes["t_end"] = t_end
    if actuator is not None:
        changes["actuator"] = actuator
    user = sc.controller_class if controller is None else from_spec(controller)
    changes["controller_class"] = with_limit(user, controller_limit)
    if patch_friction is not None:
        if not sc.ground.patches:
            raise ParameterError(f"--patch-friction: scenario {sc.name!r} has no ground "
                                 "patches ([[ground.patches]] in its file)")
        ground = replace(ground, patches=tuple(replace(p, friction=patch_friction)
                                               for p in ground.patches))
    changes["ground"] = ground
    return check_scenario(replace(sc, **changes), engine)


def train(scenario: Scenario, robot: RobotParams, count: int) -> tuple[Trailer, ...]:
    """The further trailers of a train of ``count`` trailers: ``count`` - 1 copies of
    ``robot``'s own trailer (``--trailers``).

    Raises
    ------
    ParameterError
        ``count`` not an integer >= 1, or ``scenario`` has trailers of its own (a scenario
        file's ``[[trailers]]``: its train is the file's).
    """
    require_trailer_count("sweep", count)
    if scenario.trailers:
        raise ParameterError(
            f"is given for scenario {scenario.name!r}, whose file has its own [[trailers]] "
            f"({len(scenario.trailers) + 1} trailers): give one or the other", owner="sweep",
            field="trailers", value=count, valid="no --trailers for this scenario")
    return (robot.topology.trailers[0],) * (count - 1)


def friction_configs(
    scenarios: Sequence[str], frictions: Sequence[float] | None, speed_scales: Sequence[float],
    *, mu: float | None = None, link: float | None = None, t_end: float | None = None,
    actuator: str | None = None, patch_frictions: Sequence[float] | None = None,
    controller: str | None = None, controller_limit: float | None = None,
    settings: Mapping[str, Any] | None = None, engine: str | None = None,
    trailers: int | None = None,
) -> list[dict[str, Any]]:
    """One configuration per (scenario, speed scale, friction[, patch friction]),
    scenario-major. ``frictions`` None keeps each scenario's floor friction (a patch-friction
    sweep); ``patch_frictions`` sweeps the ground patches' friction.

    A configuration holds the grid values, ``swept`` (``"friction"``, or
    ``"patch_friction"`` when ``patch_frictions`` is given) and ``setup``, the full
    description of the case's scenario (:meth:`Scenario.describe`): the case's identity for
    the sweep runner; with ``controller`` (:func:`case_scenario`) also ``controller``, its
    resolved source, and with ``controller_limit`` also that; with ``engine`` (default
    MuJoCo) also ``engine``, and ``settings`` are that engine's; with ``trailers`` (a train
    of N copies of the scenario's trailer, :func:`train`) also ``trailers``.

    Raises
    ------
    ParameterError
        An empty list, more cases than :data:`~ttwr_mj.jobs.cases.MAX_CASES` or any bad value
        (see :func:`case_scenario`), before anything runs.
    """
    lists = [("--scenario", scenarios), ("--speed-scale", speed_scales)]
    lists += [(label, v) for label, v in (("--friction", frictions),
                                          ("--patch-friction", patch_frictions))
              if v is not None]
    for label, values in lists:
        if len(values) == 0:
            raise ParameterError(f"{label} is empty: the sweep has no cases")
    count = math.prod(len(values) for _, values in lists)
    if count > MAX_CASES:
        raise ParameterError(
            f"{' x '.join(f'{label} ({len(values)})' for label, values in lists)} = {count} "
            f"cases is out of range: a sweep must have at most {MAX_CASES:g}")
    swept = "friction" if patch_frictions is None else "patch_friction"
    configs = []
    for name in scenarios:
        for kappa in speed_scales:
            for f in [None] if frictions is None else frictions:
                for pf in [None] if patch_frictions is None else patch_frictions:
                    sc = case_scenario(name, f, kappa, mu=mu, link=link, t_end=t_end,
                                       actuator=actuator, patch_friction=pf,
                                       controller=controller,
                                       controller_limit=controller_limit, settings=settings,
                                       trailers=trailers,
                                       **({"engine": engine} if engine else {}))
                    user = {} if controller is None else {"controller": (
                        "paper" if sc.controller_class is None
                        else sc.controller_class.source)}
                    if controller_limit is not None:
                        user["controller_limit"] = controller_limit
                    configs.append({
                        "scenario": sc.name, "source": name,
                        "friction": sc.ground.friction, "patch_friction": pf,
                        "swept": swept, "speed_scale": kappa,
                        "mu": sc.robot.mu, "link": sc.robot.link_length, "t_end": sc.t_end,
                        "actuator": sc.actuator, "stage": "grid", "member": 0,
                        "setup": json.loads(json.dumps(sc.describe())), **user,
                        **({"settings": dict(settings)} if settings else {}),
                        **({"engine": engine} if engine else {}),
                        **({"trailers": trailers} if trailers is not None else {}),
                    })
    return configs


def case_identity(config: Mapping[str, Any]) -> dict[str, Any]:
    """What makes a case, whichever member of its ensemble ``config`` is: the configuration
    without ``member`` and ``stage``."""
    return {k: v for k, v in config.items() if k not in ("member", "stage")}


def with_friction(config: Mapping[str, Any], value: float, stage: str) -> dict[str, Any]:
    """``config`` at another value of its swept friction (member 0), as a case of ``stage``;
    its ``setup`` rebuilt (raises ParameterError for a value out of range)."""
    changed = {**config, config["swept"]: value, "stage": stage, "member": 0}
    sc = scenario_of({**changed, "setup": None}, check=False)
    return {**changed, "setup": json.loads(json.dumps(sc.describe()))}


def members_of(config: Mapping[str, Any], members: int) -> list[dict[str, Any]]:
    """Members 1 .. members - 1 of the ensemble of ``config`` (member 0 is the case itself):
    the same configuration, started from the perturbed poses of
    :func:`ttwr_mj.studies.ensemble.perturbation`."""
    return [{**config, "member": k} for k in range(1, members)]


def scenario_of(config: Mapping[str, Any], check: bool = True) -> Scenario:
    """Rebuild a case's scenario; raises ParameterError if it no longer matches ``setup``
    (the preset changed since the sweep was planned; not checked when ``check`` is false)."""
    sc = case_scenario(config["source"], config["friction"], config["speed_scale"],
                       mu=config["mu"], link=config["link"], t_end=config["t_end"],
                       actuator=config["actuator"], patch_friction=config["patch_friction"],
                       controller=config.get("controller"),
                       controller_limit=config.get("controller_limit"),
                       settings=config.get("settings"),
                       engine=config.get("engine", MUJOCO.name),
                       trailers=config.get("trailers"))
    if check and json.loads(json.dumps(sc.describe())) != config["setup"]:
        raise ParameterError(f"the {config['scenario']!r} preset differs from the one the "
                             "sweep was planned with: plan the sweep again")
    return sc


def swept_value(config: Mapping[str, Any]) -> float:
    """The value the case's sweep varies: its floor friction or its patches' friction."""
    return config[config["swept"]]


def group_of(config: Mapping[str, Any]) -> tuple:
    """Cases that differ only in the swept friction run as one batch (and form one group of
    the onset): :data:`GROUP_FIELDS`, the friction not swept, what is swept and the engine
    and the train's trailer count where the configuration names them."""
    other = "patch_friction" if config["swept"] == "friction" else "friction"
    named = tuple(config[k] for k in ("engine", "trailers") if k in config)
    return (*(config.get(k) for k in GROUP_FIELDS), config[other], config["swept"], *named)


def run_friction_cases(configs: list[dict[str, Any]]) -> list[Outcome]:
    """The case function of :data:`FRICTION_SWEEP`: one batch (on the configurations'
    engine, default MuJoCo; on the sweep's slots, refilled) and one analytic twin.

    All ``configs`` share :func:`group_of`. The twin (recorded every control period) gives
    the deviation reference, the Coulomb estimate (with the engine's static loads) and the
    predicted slip floor (the engine's :attr:`~ttwr_mj.sim.engines.Engine.slip_floor`; NaN
    where it documents none).
    """
    scenarios = [scenario_of(c) for c in configs]
    first = scenarios[0]
    engine = get_engine(configs[0].get("engine", MUJOCO.name))
    twin = run_scenario(replace(first, record_period=first.control_period), ANALYTIC.name)
    loads = engine.static_loads(first)
    estimate = chain_estimate(first.topology, twin, loads, first.ground.patches) \
        if first.trailers else coulomb_estimate(first.robot, twin, loads, first.ground.patches)
    unit_floor = math.nan if engine.slip_floor is None else engine.slip_floor(first)
    floor = unit_floor * estimate.peak_turn_rate
    offsets = [perturbation(case_identity(c), c["member"], c.get("perturbation_scale", 1.0))
               for c in configs]
    trajs = run_batch(scenarios, engine.name, deadline=deadline(), offsets=offsets, twin=twin,
                      slots=batch_slots())
    return [Outcome(status=tr.status, message=tr.message,
                    metrics=case_metrics(tr, twin, estimate, floor, sc))
            for tr, sc in zip(trajs, scenarios, strict=True)]


#: The metrics :func:`case_metrics` writes itself into every case's record (those of the
#: contact metrics, the Coulomb estimate and the slip summary aside): resume runs a case file
#: lacking one again (:attr:`ttwr_mj.jobs.cases.Sweep.metrics`).
METRIC_NAMES = (*(f"rms_lat_slip_{wheel}" for wheel in WHEELS),
                "tractor_deviation_max_m", "trailer_deviation_max_m", "t_end_s", "s_end_m",
                "floor_predicted_mps", "twin_status", "tractor_off_path_max_m",
                "trailer_off_path_max_m", "speed_lag_max_mps", "arc_lag_max_m",
                "path_covered", "goal_distance_m", "trailer_off_twin_max_m", "left_path",
                "spin_max_rps", "torque_commanded_max_nm", "torque_applied_max_nm")


def metric_names(config: Mapping[str, Any]) -> tuple[str, ...]:
    """:data:`METRIC_NAMES`, whatever the configuration."""
    return METRIC_NAMES


#: MuJoCo's slots a batch (its engine's ``batch_size``: ``docs/choices.md``, "Why 64 cases a
#: batch"), refilled from calls of up to 2 batches' worth of cases, 128 cases
#: (:class:`~ttwr_mj.jobs.cases.Sweep`, ``queue``).
FRICTION_SWEEP = Sweep(name="friction", run=run_friction_cases, group=group_of,
                       batch_size=MUJOCO.batch_size, queue=2, timeout_s=600.0,
                       metrics=metric_names)


# ---------------------------------------------------------------------------- metrics
def monotone(traj: Trajectory, tol: float = 1e-9) -> Trajectory:
    """``traj`` with a non-decreasing arc length, for :func:`ttwr_mj.core.metrics.deviation`.

    Dips of s below ``tol`` [m] (rounding at a standstill: v = -1e-19 m/s) are flattened by
    the running maximum; the run is cut before the first larger dip (a robot rolling back
    after it broke down).
    """
    s = traj["s"]
    top = np.maximum.accumulate(s)
    drops = np.flatnonzero(top - s > tol)
    k = len(s) if len(drops) == 0 else max(1, int(drops[0]))
    data = {c: v[:k] for c, v in traj.data.items()}
    data["s"] = top[:k]
    return Trajectory(data, traj.meta, traj.status, traj.message)


def case_metrics(traj: Trajectory, twin: Trajectory, estimate: CoulombEstimate,
                 floor_predicted: float, scenario: Scenario) -> dict[str, Any]:
    """Slip, deviation and contact numbers of one MuJoCo run, JSON-ready.

    Per wheel the largest and RMS lateral slip (``max_lat_slip_<wheel>``,
    ``rms_lat_slip_<wheel>``) and the largest longitudinal slip; over all wheels those of
    :func:`ttwr_mj.core.metrics.contact_metrics`; the largest tractor and trailer distance to the
    twin at equal arc length (:func:`ttwr_mj.core.metrics.deviation` of the :func:`monotone`
    runs); the largest friction use and gear residual; the twin's Coulomb estimate and peak
    speed; ``floor_predicted_mps``, the documented slip floor at the twin's largest v omega.

    Past the onset: the time and arc length spent slipping, the slip distance and the energy
    friction dissipated (:func:`ttwr_mj.core.regime.slip_summary`), the tractor's and the
    trailer's largest cross-track error against the path (``*_off_path_max_m``), the speed
    lag behind the target (``speed_lag_max_mps`` = max(v~ - v), ``arc_lag_max_m`` =
    max(s~ - s)), the fraction of the path covered, the largest wheel spin rate
    (``spin_max_rps``, against the motor's no-load speed) and the largest commanded and
    applied torques.
    """
    out: dict[str, Any] = {k: float(v) for k, v in contact_metrics(traj).items()}
    for wheel in WHEELS:
        lat = traj[f"lat_slip_{wheel}"]
        out[f"rms_lat_slip_{wheel}"] = float(np.sqrt(np.mean(lat * lat)))
    dev = deviation(monotone(traj), monotone(twin))
    out["tractor_deviation_max_m"] = dev["tractor_max_m"]
    out["trailer_deviation_max_m"] = dev["trailer_max_m"]
    out["t_end_s"] = float(traj["t"][-1])
    out["s_end_m"] = float(traj["s"][-1])
    out["floor_predicted_mps"] = floor_predicted
    out.update(estimate.summary())
    out["twin_status"] = str(twin.status)
    out.update(slip_summary(traj))
    path, speed = scenario.path, scenario.speed_target
    regime = traj.meta["regime"]
    out["tractor_off_path_max_m"] = regime["tractor_off_path_max_m"]
    out["trailer_off_path_max_m"] = float(cross_track(path, traj.trailer_xy()).max())
    target = np.array([speed(t) for t in traj["t"]]).reshape(-1, 3)
    out["speed_lag_max_mps"] = float(np.max(target[:, 0] - traj["v"]))
    out["arc_lag_max_m"] = float(np.max(target[:, 2] - traj["s"]))
    out["path_covered"] = regime["path_covered"]
    out["goal_distance_m"] = regime.get("goal_distance_m")
    out["trailer_off_twin_max_m"] = regime.get("trailer_off_twin_max_m")
    out["left_path"] = regime.get("left_path")
    out["spin_max_rps"] = float(max(np.abs(traj[c]).max() for c in SPIN_COLUMNS))
    out["torque_commanded_max_nm"] = float(max(np.abs(traj[c]).max() for c in ("T_r", "T_l")))
    out["torque_applied_max_nm"] = float(max(np.abs(traj[c]).max() for c in APPLIED_COLUMNS))
    return out
