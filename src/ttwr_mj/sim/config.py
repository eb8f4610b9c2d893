"""Scenario files: TOML, read with :mod:`tomllib`, validated whole before anything runs.

A file starts with its format's version, ``schema = 2`` (:data:`SCHEMA`), and has the
sections ``[robot]``, ``[[trailers]]`` (a train: the trailers behind the robot's own),
``[path]`` (required, with ``kind``), ``[speed]`` (required, with
``kind``), ``[static_speed]``, ``[controller]`` (the paper's gains, or
``class = "FILE.py:ClassName"`` and that class's keyword arguments), ``[run]``, one section
per engine with settings (``[mujoco]``: :func:`ttwr_mj.sim.engines.names`), ``[motor]`` and
``[ground]`` (the floor's ``friction`` and its array of tables ``[[ground.patches]]``); see
``docs/scenario-files.md`` for every key and ``scenarios/*.toml`` for the shipped ones. A file
without ``schema`` is version 1 (the floor's friction under ``[mujoco]``) and is read as its
version 2 (``docs/migrations.md``).
Any error (syntax, unknown key, wrong type, missing key, value out of range, bad waypoint
file) raises :class:`~ttwr_mj.core.errors.ConfigError` naming the file, the key and what was
expected; unknown keys get a "did you mean" suggestion.
"""

from __future__ import annotations

import difflib
import functools
import tomllib
import typing
from dataclasses import fields, replace
from importlib.resources import files
from pathlib import Path
from typing import Any

from ttwr_mj.core.curves import Circle, CompositeCurve, Curve, Cycloid, Polynomial, WaypointSpline
from ttwr_mj.core.errors import ConfigError, ParameterError, PathError
from ttwr_mj.core.formats import FORMATS
from ttwr_mj.core.params import (
    Ground,
    GroundPatch,
    MotorParams,
    PaperGains,
    RobotParams,
)
from ttwr_mj.core.profiles import CycloidNatural, RampCruise, RestToRest, SpeedProfile
from ttwr_mj.core.topology import Topology, Trailer, Wheel
from ttwr_mj.sim import engines
from ttwr_mj.sim.loader import FORMAT as CONTROLLER_FORMAT
from ttwr_mj.sim.loader import ControllerClass, resolve
from ttwr_mj.sim.scenario import Scenario

__all__ = [
    "GROUND_KEYS",
    "PAIR",
    "PATCH_KEYS",
    "PATH_KEYS",
    "PRESETS",
    "RUN_KEYS",
    "SCENARIO_DIR",
    "SCHEMA",
    "SPEED_KEYS",
    "load_scenario",
    "named_scenario",
    "preset",
    "scenario_file",
    "sections",
]

#: The scenario files that ship with the package (package data ``ttwr_mj.scenarios``, built
#: from the checkout's scenarios/).
SCENARIO_DIR = Path(files("ttwr_mj.scenarios"))
#: The paper's three scenarios; each ships as ``SCENARIO_DIR/NAME.toml``.
PRESETS = ("cycloid", "polynomial", "circle")

NUMBER, STRING, INTEGER, BOOLEAN = "a number", "a string", "an integer", "true or false"
NUMBERS, POINTS, TABLES = "a list of numbers", "a list of [x, y] pairs", "a list of tables"
PAIR = "a pair [x, y] of numbers"

PATH_KEYS: dict[str, dict[str, str]] = {
    "cycloid": {"c1": NUMBER, "c2": NUMBER, "c3": NUMBER, "D": NUMBER, "H": NUMBER},
    "polynomial": {"coefficients": NUMBERS, "t_range": NUMBERS},
    "circle": {"radius": NUMBER, "laps": NUMBER, "turn": STRING},
    "arc": {"radius": NUMBER, "angle": NUMBER, "turn": STRING},
    "waypoints": {"points": POINTS, "file": STRING, "closed": BOOLEAN},
    "composite": {"segments": TABLES},
}
SPEED_KEYS: dict[str, dict[str, str]] = {
    "rest_to_rest": {"length": NUMBER, "alpha": NUMBER, "scale": NUMBER},
    "ramp_cruise": {"speed": NUMBER, "alpha": NUMBER, "scale": NUMBER},
    "cycloid_natural": {"c1": NUMBER, "c2": NUMBER, "c3": NUMBER, "scale": NUMBER},
}
RUN_KEYS = {"target": STRING, "disturbance": STRING, "phi0": NUMBER, "t_end": NUMBER,
            "speed_scale": NUMBER, "control_period": NUMBER, "record_period": NUMBER,
            "actuator": STRING}
GROUND_KEYS = {"friction": NUMBER, "patches": TABLES}
PATCH_KEYS = {"center": PAIR, "size": PAIR, "yaw": NUMBER, "friction": NUMBER}
#: The version of the scenario-file format this code writes; it reads this one and version 1
#: (``docs/migrations.md``).
SCHEMA = FORMATS["scenario"]


def sections() -> tuple[str, ...]:
    """The top-level keys of a scenario file: ``schema``, ``name``, the sections, and one
    section per registered engine with settings."""
    plants = tuple(n for n in engines.names() if engines.get(n).settings_type is not None)
    return ("schema", "name", "robot", "trailers", "path", "speed", "static_speed",
            "controller", "run", *plants, "motor", "ground")


def _kind_of(annotation: Any) -> str:
    hint = {"float": NUMBER, "int": INTEGER, "str": STRING, "bool": BOOLEAN}
    return hint[annotation if isinstance(annotation, str) else annotation.__name__]


def _dataclass_keys(cls: type) -> dict[str, str]:
    hints = typing.get_type_hints(cls)
    return {f.name: _kind_of(hints[f.name]) for f in fields(cls)}


class _Reader:
    """Checks one file's tables against their schemas, naming the file and the key."""

    def __init__(self, file: Path) -> None:
        self.file = file

    def fail(self, where: str, message: str) -> ConfigError:
        return ConfigError(f"{self.file}: {where}: {message}")

    def check(self, where: str, table: Any, schema: dict[str, str],
              required: tuple[str, ...] = ()) -> dict[str, Any]:
        if not isinstance(table, dict):
            raise self.fail(where, f"expected a table, got {table!r}")
        for key in table:
            if key not in schema:
                close = difflib.get_close_matches(key, list(schema), n=1)
                hint = f"; did you mean {close[0]!r}?" if close else ""
                raise self.fail(f"{where}.{key}",
                                f"unknown key{hint} (known: {', '.join(schema)})")
        for key in required:
            if key not in table:
                raise self.fail(f"{where}.{key}", "missing required key")
        for key, value in table.items():
            if not self._is(value, schema[key]):
                raise self.fail(f"{where}.{key}",
                                f"expected {schema[key]}, got {value!r} ({type(value).__name__})")
        return table

    @staticmethod
    def _is(value: Any, kind: str) -> bool:
        def number(v: Any) -> bool:
            return isinstance(v, int | float) and not isinstance(v, bool)

        if kind == NUMBER:
            return number(value)
        if kind == INTEGER:
            return isinstance(value, int) and not isinstance(value, bool)
        if kind == STRING:
            return isinstance(value, str)
        if kind == BOOLEAN:
            return isinstance(value, bool)
        if kind == NUMBERS:
            return isinstance(value, list) and all(number(v) for v in value)
        if kind == POINTS:
            return isinstance(value, list) and all(
                isinstance(p, list) and len(p) == 2 and all(number(v) for v in p) for p in value)
        if kind == PAIR:
            return isinstance(value, list) and len(value) == 2 and all(number(v) for v in value)
        return isinstance(value, list) and all(isinstance(v, dict) for v in value)

    def build(self, where: str, factory: Any, **kwargs: Any) -> Any:
        """Construct, turning the object's own validation error into a ConfigError."""
        try:
            return factory(**kwargs)
        except (ParameterError, PathError, TypeError) as exc:
            raise self.fail(where, str(exc)) from None

    def kind(self, where: str, table: Any, schemas: dict[str, dict[str, str]]) -> tuple:
        """The ``kind`` of a path or speed table and its checked other keys."""
        if not isinstance(table, dict) or "kind" not in table:
            raise self.fail(f"{where}.kind",
                            f"missing required key (one of {', '.join(schemas)})")
        kind = table["kind"]
        if not isinstance(kind, str):
            raise self.fail(f"{where}.kind", f"must be one of {', '.join(schemas)}, got "
                                             f"{kind!r} ({type(kind).__name__})")
        if kind not in schemas:
            close = difflib.get_close_matches(str(kind), list(schemas), n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise self.fail(f"{where}.kind", f"{kind!r} is not one of "
                                             f"{', '.join(schemas)}{hint}")
        rest = {k: v for k, v in table.items() if k != "kind"}
        return kind, self.check(where, rest, schemas[kind])

    # -- sections ---------------------------------------------------------------------------
    def path(self, where: str, table: Any) -> Curve:
        kind, args = self.kind(where, table, PATH_KEYS)
        if kind == "cycloid":
            span = {"D", "H"} & set(args)
            if span:
                if span != {"D", "H"} or {"c1", "c3"} & set(args):
                    raise self.fail(where, "give either D and H (Eq. 33) or c1, c2, c3 (Eq. 32)")
                return self.build(where, Cycloid.from_span, **args)
            return self.build(where, Cycloid, **args)
        if kind == "polynomial":
            if "t_range" in args:
                args["t_range"] = tuple(args["t_range"])
            return self.build(where, Polynomial, **args)
        if kind == "circle":
            return self.build(where, Circle, **args)
        if kind == "arc":
            self.check(where, args, PATH_KEYS[kind], required=("radius", "angle"))
            return self.build(where, Circle.arc, **args)
        if kind == "waypoints":
            if ("points" in args) == ("file" in args):
                raise self.fail(where, "give exactly one of 'points' or 'file'")
            if "file" in args:
                csv = (self.file.parent / args.pop("file")).resolve()
                return self.build(where, WaypointSpline.from_csv, file=csv, **args)
            return self.build(where, WaypointSpline, **args)
        self.check(where, args, PATH_KEYS[kind], required=("segments",))
        segments = [self.path(f"{where}.segments[{i}]", seg)
                    for i, seg in enumerate(args["segments"])]
        return self.build(where, CompositeCurve, segments=segments)

    def speed(self, where: str, table: Any, path: Curve) -> SpeedProfile:
        kind, args = self.kind(where, table, SPEED_KEYS)
        if kind == "rest_to_rest":
            return self.build(where, RestToRest, **{"length": path.length, **args})
        if kind == "ramp_cruise":
            return self.build(where, RampCruise, **args)
        return self.build(where, CycloidNatural, **args)

    def robot(self, table: dict[str, Any]) -> RobotParams:
        keys = {**_dataclass_keys(RobotParams), "gear_ratio": NUMBER}
        args = dict(self.check("[robot]", table, keys))
        if "gear_ratio" in args:
            if "mu" in args:
                raise self.fail("[robot]", "give mu or gear_ratio (mu = 1 - m), not both")
            return self.build("[robot]", RobotParams.from_gear_ratio,
                              m=args.pop("gear_ratio"), **args)
        return self.build("[robot]", RobotParams, **args)

    def trailers(self, tables: Any, robot: RobotParams) -> tuple[Trailer, ...]:
        """The ``[[trailers]]`` tables: the trailers hitched behind the robot's own, trailer
        k + 1 the k-th table; each key a field of
        :class:`~ttwr_mj.core.topology.Trailer` (``mu`` or ``gear_ratio``; ``wheel_mass``,
        ``wheel_radius``, ``wheel_spin_inertia``, ``wheel_yaw_inertia`` for its wheels),
        and a key not given is the robot's trailer's."""
        if not (isinstance(tables, list) and all(isinstance(t, dict) for t in tables)):
            raise self.fail("[[trailers]]", f"expected an array of tables, got {tables!r}")
        first = robot.topology.trailers[0]
        wheel_keys = {f"wheel_{f.name}": f.name for f in fields(Wheel)}
        keys = {**{f.name: NUMBER for f in fields(Trailer) if f.name != "wheel"},
                **dict.fromkeys(wheel_keys, NUMBER), "gear_ratio": NUMBER}
        out = []
        for i, table in enumerate(tables):
            where = f"[[trailers]][{i}] (trailer {i + 1})"
            args = dict(self.check(where, table, keys))
            if "gear_ratio" in args:
                if "mu" in args:
                    raise self.fail(where, "give mu or gear_ratio (mu = 1 - m), not both")
                args["mu"] = 1.0 - args.pop("gear_ratio")
            wheel = {wheel_keys[k]: args.pop(k) for k in list(args) if k in wheel_keys}
            trailer = replace(first, wheel=replace(first.wheel, **wheel), **args)
            self.build(where, Topology, tractor=robot.topology.tractor,  # names index i + 1
                       trailers=(first, *out, trailer))
            out.append(trailer)
        return tuple(out)

    def controller(self, table: Any) -> tuple[PaperGains, ControllerClass | None]:
        """The paper's gains and the user's controller of a ``[controller]`` table: with
        ``class = "FILE.py:ClassName"`` (a file relative to the scenario file's folder) or
        ``"module:ClassName"``, the other keys are that class's keyword arguments (the gains
        stay the defaults); without ``class`` (or ``class = "paper"``) they are the paper's
        gains (:class:`PaperGains`)."""
        where = "[controller]"
        if not isinstance(table, dict):
            raise self.fail(where, f"expected a table, got {table!r}")
        rest = {k: v for k, v in table.items() if k != "class"}
        source = table.get("class", "paper")
        if not isinstance(source, str):
            raise self.fail(f"{where}.class", f"expected {STRING} ({CONTROLLER_FORMAT}), got "
                                              f"{source!r}")
        try:
            resolved = resolve(source, self.file.parent)
            if resolved is not None:
                return PaperGains(), ControllerClass(resolved, rest)
        except ConfigError as exc:
            raise self.fail(f"{where}.class", str(exc)) from None
        schema = {"class": STRING, **_dataclass_keys(PaperGains)}
        return self.build(where, PaperGains, **self.check(where, rest, schema)), None

    def ground(self, table: Any) -> Ground:
        """The ``[ground]`` table: the floor's friction and its ``[[ground.patches]]``, each
        checked and built."""
        ground = self.check("[ground]", table, GROUND_KEYS)
        out = []
        for i, patch in enumerate(ground.get("patches", [])):
            where = f"[[ground.patches]][{i}]"
            args = self.check(where, patch, PATCH_KEYS, required=("center", "size", "friction"))
            out.append(self.build(where, GroundPatch, **{
                **args, "center": tuple(args["center"]), "size": tuple(args["size"])}))
        friction = {"friction": ground["friction"]} if "friction" in ground else {}
        return self.build("[ground]", Ground, patches=tuple(out), **friction)

    def migrated(self, doc: dict[str, Any]) -> dict[str, Any]:
        """The file as a version :data:`SCHEMA` document, without ``schema``: a version 1
        file's ``[mujoco] friction`` becomes ``[ground] friction``; any other version, or
        a version 2 file with ``[mujoco] friction``, raises ConfigError naming the change."""
        version = doc.get("schema", 1)
        if isinstance(version, bool) or not isinstance(version, int) \
                or version not in (1, SCHEMA):
            raise self.fail("schema", f"{version!r} is not a version this ttwr-mj reads "
                                      f"(1 or {SCHEMA}; docs/migrations.md)")
        doc = {k: v for k, v in doc.items() if k != "schema"}
        mujoco, ground = doc.get("mujoco"), doc.get("ground", {})
        if not (isinstance(mujoco, dict) and "friction" in mujoco):
            return doc
        if version == SCHEMA:
            raise self.fail("[mujoco].friction", f"the floor's friction is [ground] friction "
                                                 f"since schema {SCHEMA} (the ground is the "
                                                 "same for every plant; docs/migrations.md)")
        if not isinstance(ground, dict) or "friction" in ground:
            raise self.fail("[ground].friction", "a version 1 file (no schema key) gives the "
                                                 "friction under [mujoco]; give it once")
        return {**doc, "mujoco": {k: v for k, v in mujoco.items() if k != "friction"},
                "ground": {**ground, "friction": mujoco["friction"]}}


def load_scenario(file: str | Path) -> Scenario:
    """Read and validate a scenario file; nothing is run on a half-valid file."""
    file = Path(file)
    try:
        doc = tomllib.loads(file.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"{file}: no such scenario file") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{file}: not a text file (TOML is UTF-8): {exc}") from None
    except OSError as exc:  # a folder, no permission, ...
        raise ConfigError(f"{file}: cannot read the scenario file: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{file}: TOML syntax error: {exc}") from None
    rd = _Reader(file)
    known = sections()
    for key in doc:
        if key not in known:
            close = difflib.get_close_matches(key, known, n=1)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise rd.fail(key, f"unknown section{hint} (known: {', '.join(known)})")
    doc = rd.migrated(doc)
    for required in ("path", "speed"):
        if required not in doc:
            raise rd.fail(f"[{required}]", "missing required section")
    name = doc.get("name", file.stem)
    if not isinstance(name, str):
        raise rd.fail("name", f"expected {STRING}, got {name!r}")
    path = rd.path("[path]", doc["path"])
    speed = rd.speed("[speed]", doc["speed"], path)
    static = rd.speed("[static_speed]", doc["static_speed"], path) if "static_speed" in doc \
        else None
    robot = rd.robot(doc.get("robot", {}))
    trailers = rd.trailers(doc.get("trailers", []), robot)
    gains, controller_class = rd.controller(doc.get("controller", {}))
    settings = {}
    for engine in engines.names():
        kind = engines.get(engine).settings_type
        if kind is not None and engine in doc:
            where = f"[{engine}]"
            settings[engine] = rd.build(where, kind, **rd.check(where, doc[engine],
                                                                _dataclass_keys(kind)))
    motor = rd.build("[motor]", MotorParams, **rd.check(
        "[motor]", doc.get("motor", {}), _dataclass_keys(MotorParams)))
    ground = rd.ground(doc.get("ground", {}))
    run = rd.check("[run]", doc.get("run", {}), RUN_KEYS)
    periods = [s.control_period for s in settings.values() if hasattr(s, "control_period")]
    if "control_period" not in run and periods:
        run = {**run, "control_period": periods[0]}
    return rd.build("[run]", Scenario, name=name, path=path, speed=speed, static_speed=static,
                    robot=robot, gains=gains, settings=settings, motor=motor,
                    ground=ground, controller_class=controller_class, trailers=trailers, **run)


def scenario_file(name: str) -> Path:
    """The shipped file of a paper scenario (``SCENARIO_DIR/NAME.toml``)."""
    return SCENARIO_DIR / f"{name}.toml"


def preset(name: str) -> Scenario:
    """The paper's scenario ``name`` (cycloid, polynomial or circle), read from its file
    once a process (a scenario is immutable; the studies ask for it case by case, and its
    path's tables take tens of milliseconds to build)."""
    if name not in PRESETS:
        raise ParameterError(f"scenario = {name!r} is not one of {', '.join(PRESETS)}")
    return _shipped(name)


@functools.cache
def _shipped(name: str) -> Scenario:
    return load_scenario(scenario_file(name))


def named_scenario(name: str) -> Scenario:
    """The paper's scenario ``name`` (one of :data:`PRESETS`) or the scenario file of that
    path (``*.toml``).

    Raises
    ------
    ParameterError
        An unknown name.
    ConfigError
        A bad scenario file.
    """
    if name.endswith(".toml"):
        return load_scenario(name)
    if name not in PRESETS:
        raise ParameterError(f"scenario = {name!r} is not one of {', '.join(PRESETS)} "
                             "(or a scenario file NAME.toml)")
    return preset(name)
