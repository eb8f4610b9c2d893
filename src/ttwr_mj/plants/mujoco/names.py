"""Names of every MJCF element that code touches, and the model paths.

A constants module in the manner of MuJoCo Playground's ``go1_constants.py``: code never
spells an element name or indexes ``qpos`` by position; it resolves these names once after
compiling (:class:`ttwr_mj.plants.mujoco.index.ModelIndex`).
``tests/plants/mujoco/test_mjcf.py`` checks that each one exists in the compiled model.

What the robot has one of per trailer (its link, hitch, gear, body, wheels, site and
sensors) is named by :func:`trailer_names` from the trailer's index, as
:mod:`ttwr_mj.core.topology` names its pose and hitch: trailer 0 keeps today's names, trailer
k >= 1 takes the suffix ``_{k}`` on the word of its body (``link_1``, ``hitch_1``,
``trailer_1_hinge``, ``trailer_1_right_wheel``); :func:`trailer_renames` maps trailer 0's
names to trailer k's for the builder's copy. :func:`element_names` lists every element
of a topology's model; the module's tuples (:data:`BODIES` ...) are those of the one-trailer
robot.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib.resources import files
from pathlib import Path

from ttwr_mj.core.params import DRIVEN_WHEELS, WHEELS, RobotParams
from ttwr_mj.core.topology import Topology, axle_wheels, hitch_suffix, trailer_body

# ---------------------------------------------------------------------------- model files
#: The MJCF files: the package data ``ttwr_mj.models``, built from the checkout's models/.
MODELS_DIR = Path(files("ttwr_mj.models"))
ROBOT_XML = MODELS_DIR / "ttwr.xml"  # robot only
SCENE_XML = MODELS_DIR / "scene.xml"  # robot + floor, light, cameras (the default model)
DEFAULT_MODEL = SCENE_XML

# ---------------------------------------------------------------------------- one per trailer


@dataclass(frozen=True)
class TrailerNames:
    """The names of trailer k's elements: its hitch (on the body before it) and its body
    (its wheels are those of :meth:`ttwr_mj.core.topology.Topology.wheels`)."""

    link: str  # body: intermediate link, frame at the hitch point, points from Q_k to it (+x)
    hitch: str  # vertical hinge at the hitch point, link relative to the body before it
    link_pitch: str  # lateral hinge at the hitch point (no load through the link in pitch)
    link_roll: str  # longitudinal hinge at the hitch point (no load through it in roll)
    link_geom: str  # visual capsule from the hitch point to Q_k
    gear: str  # joint equality realising beta_k = mu_k phi_k (Eq. 4)
    body: str  # the trailer, frame origin at Q_k (its axle midpoint)
    hinge: str  # vertical hinge at Q_k, trailer relative to its link: psi2 = -beta_k
    chassis: str  # visual
    site: str  # Q_k
    sensors: tuple[str, str, str, str]  # framepos, framequat, framelinvel, frameangvel of Q_k


def trailer_names(k: int) -> TrailerNames:
    """The element names of trailer ``k`` (0: today's trailer)."""
    n, body = hitch_suffix(k), trailer_body(k)
    return TrailerNames(
        link=f"link{n}", hitch=f"hitch{n}", link_pitch=f"link{n}_pitch",
        link_roll=f"link{n}_roll", link_geom=f"link{n}_rod", gear=f"gear{n}", body=body,
        hinge=f"{body}_hinge", chassis=f"{body}_chassis", site=f"{body}_axle_center",
        sensors=(f"{body}_pos", f"{body}_quat", f"{body}_linvel", f"{body}_angvel"))


def wheel_names(wheel: str) -> tuple[str, ...]:
    """The names of ``wheel``'s body, spin hinge, tire, rim and floor pair."""
    return tuple(f.format(wheel) for f in (WHEEL_BODY, WHEEL_JOINT, WHEEL_GEOM,
                                           WHEEL_RIM_GEOM, FLOOR_PAIR))


def trailer_renames(k: int) -> dict[str, str]:
    """Each name of trailer 0's elements (its hitch, body, site, sensors, gear, wheels and
    their floor pairs) mapped to trailer ``k``'s: the builder copies trailer 0's elements of
    the static MJCF for every further trailer of a chain and renames them with this."""
    first, other = trailer_names(0), trailer_names(k)
    pairs = [*zip(vars(first).values(), vars(other).values(), strict=True)]
    for w0, wk in zip(axle_wheels(first.body), axle_wheels(other.body), strict=True):
        pairs += zip(wheel_names(w0), wheel_names(wk), strict=True)
    return {old: new for a, b in pairs
            for old, new in (zip(a, b, strict=True) if isinstance(a, tuple) else [(a, b)])}


#: The one-trailer robot's trailer.
TRAILER = trailer_names(0)

# ---------------------------------------------------------------------------- bodies
TRACTOR_BODY = "tractor"  # free body, frame origin at P (tractor axle midpoint)
CASTER_BODY = "caster_fork"  # front spring caster, L_c ahead of P, on a vertical slide
REAR_CASTER_BODY = "rear_caster_fork"  # rear spring caster, L_c behind P, on a vertical slide
LINK_BODY = TRAILER.link  # intermediate link, frame at P, points from Q to P along +x
TRAILER_BODY = TRAILER.body  # frame origin at Q (trailer axle midpoint)

# The four wheels (ttwr_mj.core.params.WHEELS), in the order of the contact columns.

#: The names of a wheel's body, spin hinge (about the body y axis, the axle), collision geom
#: (group 3), visual cylinder and explicit pair with the floor, from the wheel's name.
WHEEL_BODY, WHEEL_JOINT, WHEEL_GEOM, WHEEL_RIM_GEOM, FLOOR_PAIR = (
    "{}_wheel", "{}_spin", "{}_tire", "{}_rim", "floor_{}")
WHEEL_BODIES = {w: WHEEL_BODY.format(w) for w in WHEELS}
WHEEL_JOINTS = {w: WHEEL_JOINT.format(w) for w in WHEELS}
WHEEL_GEOMS = {w: WHEEL_GEOM.format(w) for w in WHEELS}
WHEEL_RIM_GEOMS = {w: WHEEL_RIM_GEOM.format(w) for w in WHEELS}

# ---------------------------------------------------------------------------- joints
ROOT_JOINT = "tractor_root"  # free joint of the tractor
HITCH_JOINT = TRAILER.hitch  # vertical hinge at P, link relative to tractor: psi1 = beta - phi
LINK_PITCH_JOINT = TRAILER.link_pitch  # lateral hinge at P (no load through the link in pitch)
LINK_ROLL_JOINT = TRAILER.link_roll  # longitudinal hinge at P (no load through the link in roll)
TRAILER_JOINT = TRAILER.hinge  # vertical hinge at Q, trailer relative to link: psi2 = -beta
CASTER_JOINT = "caster_slide"  # vertical slide of the front caster, preloaded spring + damper
REAR_CASTER_JOINT = "rear_caster_slide"  # the same for the rear caster

# ---------------------------------------------------------------------------- geoms
FLOOR_GEOM = "floor"  # in scene.xml
CASTER_GEOM = "caster"  # frictionless ball of the front spring caster (column load_caster)
REAR_CASTER_GEOM = "rear_caster"  # frictionless ball of the rear spring caster (load_rear_caster)
CASTER_BALL_GEOM = "caster_ball"  # visual of the front caster
REAR_CASTER_BALL_GEOM = "rear_caster_ball"  # visual of the rear caster
TRACTOR_CHASSIS_GEOM = "tractor_chassis"  # visual
CASTER_STRUT_GEOM = "caster_strut"  # visual, P to the front caster
REAR_CASTER_STRUT_GEOM = "rear_caster_strut"  # visual, P to the rear caster
LINK_GEOM = TRAILER.link_geom  # visual capsule from P to Q
TRAILER_CHASSIS_GEOM = TRAILER.chassis  # visual

#: Ground patches (``Scenario.ground``), added by ``mjcf.build_spec`` beside the floor.
PATCH_GEOM = "ground_patch_{index}"
#: The mesh of each ground patch's geom (its bevelled mat, ``mjcf.patch_vertices``).
PATCH_MESH = "ground_patch_{index}"

# ---------------------------------------------------------------------------- contact pairs
#: The explicit wheel-floor pairs of scene.xml (README step 12), and those the builder adds
#: for each wheel on each ground patch.
FLOOR_PAIRS = {w: FLOOR_PAIR.format(w) for w in WHEELS}
PATCH_PAIR = "ground_patch_{index}_{wheel}"

# ---------------------------------------------------------------------------- sites
TRACTOR_SITE = "tractor_axle_center"  # P
TRAILER_SITE = TRAILER.site  # Q

# ---------------------------------------------------------------------------- equality
GEAR_EQUALITY = TRAILER.gear  # joint equality realising beta = mu * phi (Eq. 4)

# ---------------------------------------------------------------------------- actuators
MOTOR_RIGHT = "T_r"  # motor on the right tractor wheel [N m], positive drives forward
MOTOR_LEFT = "T_l"  # motor on the left tractor wheel [N m]
MOTORS = (MOTOR_RIGHT, MOTOR_LEFT)
#: Spin rate [rad/s] of each driven wheel (a ``jointvel`` sensor added by the builder).
SPIN_SENSORS = {w: f"{w}_spin_rate" for w in DRIVEN_WHEELS}

# ---------------------------------------------------------------------------- sensors
# All world-frame, read in this order from one slice of ``data.sensordata``.
TRACTOR_POS_SENSOR = "tractor_pos"  # framepos of P, 3
TRACTOR_QUAT_SENSOR = "tractor_quat"  # framequat of the tractor, 4 (w, x, y, z)
TRACTOR_LINVEL_SENSOR = "tractor_linvel"  # framelinvel of P, 3
TRACTOR_ANGVEL_SENSOR = "tractor_angvel"  # frameangvel of the tractor, 3
TRAILER_POS_SENSOR = TRAILER.sensors[0]  # framepos of Q, 3
TRAILER_QUAT_SENSOR = TRAILER.sensors[1]  # framequat of the trailer, 4
TRAILER_LINVEL_SENSOR = TRAILER.sensors[2]  # framelinvel of Q, 3
TRAILER_ANGVEL_SENSOR = TRAILER.sensors[3]  # frameangvel of the trailer, 3

# ---------------------------------------------------------------------------- cameras, keys
OVERVIEW_CAMERA = "overview"  # fixed, in scene.xml
TRACK_CAMERA = "track"  # mode="trackcom" on the tractor (follows the whole robot's COM)
HOME_KEY = "home"  # straight pose at rest at the origin

CASTER_BODIES = (CASTER_BODY, REAR_CASTER_BODY)  # front, rear
CASTER_JOINTS = (CASTER_JOINT, REAR_CASTER_JOINT)


def element_names(topology: Topology) -> dict[str, tuple[str, ...]]:
    """Every element of the model of ``topology`` that code touches, by kind (``body``,
    ``joint``, ``geom``, ``site``, ``equality``, ``actuator``, ``sensor``, ``camera``,
    ``key``, ``pair``), in the order of the spec's lookups."""
    chain = [trailer_names(k) for k in range(len(topology.trailers))]
    wheels = topology.wheels()
    return {
        "body": (TRACTOR_BODY, *(n for t in chain for n in (t.link, t.body)), *CASTER_BODIES,
                 *map(WHEEL_BODY.format, wheels)),
        "joint": (ROOT_JOINT, *(n for t in chain
                                for n in (t.hitch, t.link_pitch, t.link_roll, t.hinge)),
                  *CASTER_JOINTS, *map(WHEEL_JOINT.format, wheels)),
        "geom": (FLOOR_GEOM, CASTER_GEOM, REAR_CASTER_GEOM, TRACTOR_CHASSIS_GEOM,
                 CASTER_STRUT_GEOM, REAR_CASTER_STRUT_GEOM,
                 *(n for t in chain for n in (t.link_geom, t.chassis)), CASTER_BALL_GEOM,
                 REAR_CASTER_BALL_GEOM, *map(WHEEL_GEOM.format, wheels),
                 *map(WHEEL_RIM_GEOM.format, wheels)),
        "site": (TRACTOR_SITE, *(t.site for t in chain)),
        "equality": tuple(t.gear for t in chain),
        "actuator": MOTORS,
        "sensor": (TRACTOR_POS_SENSOR, TRACTOR_QUAT_SENSOR, TRACTOR_LINVEL_SENSOR,
                   TRACTOR_ANGVEL_SENSOR, *(n for t in chain for n in t.sensors)),
        "camera": (OVERVIEW_CAMERA, TRACK_CAMERA),
        "key": (HOME_KEY,),
        "pair": tuple(map(FLOOR_PAIR.format, wheels)),
    }


_ROBOT = element_names(RobotParams().topology)
BODIES = _ROBOT["body"]
JOINTS = _ROBOT["joint"]
GEOMS = _ROBOT["geom"]
SITES = _ROBOT["site"]
EQUALITIES = _ROBOT["equality"]
SENSORS = _ROBOT["sensor"]
CAMERAS = _ROBOT["camera"]
KEYS = _ROBOT["key"]
PAIRS = _ROBOT["pair"]
