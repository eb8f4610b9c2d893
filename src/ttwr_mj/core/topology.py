"""The robot's topology as data: a tractor and a chain of trailers, and the names of each.

A :class:`Topology` is what is fixed in the robot's shape: the tractor (its mass properties
and its axle of two driven wheels) and a list of :class:`Trailer` records, each hitched at the
axle midpoint of the body before it by its link, with its gear coefficient, its mass
properties and its own axle (wheels and track). It is validated on construction: a bad value
raises :class:`~ttwr_mj.core.errors.ParameterError` naming the body (``tractor``,
``trailers[k]``, k the trailer's index), the field, the value and the valid range. Today's robot
(:class:`ttwr_mj.core.params.RobotParams`) is the one-trailer case,
:attr:`ttwr_mj.core.params.RobotParams.topology`. The names of everything that has one per
trailer are generated here, so that a chain gets them without any literal list to extend:
the controller's observation (:meth:`Topology.observation_fields`, the fields of
:class:`ttwr_mj.core.contract.Observation`), the trajectory's base columns
(:meth:`Topology.base_columns`, :data:`ttwr_mj.core.trajectory.BASE_COLUMNS`) and the wheels
(:meth:`Topology.wheels`, :data:`ttwr_mj.core.params.WHEELS`; the MuJoCo names in
:mod:`ttwr_mj.plants.mujoco.names` follow).

Naming: trailer k (k = 0 is today's trailer) has its pose ``x{k}, y{k}, theta{k}`` (Q_k, the
midpoint of its axle, and its yaw); the first hitch keeps ``phi`` and ``beta``, hitch k >= 1
gets ``phi_{k}`` and ``beta_{k}`` (``phi0`` already names the initial hitch angle of a run).
Hitch k joins trailer k to the body before it (the tractor for k = 0). ``docs/model.md``
(section 9) derives the slip-free model of a chain (:mod:`ttwr_mj.core.chain`).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from ttwr_mj.core.errors import ParameterError, require_finite, require_positive

__all__ = [
    "MAX_MAGNITUDE",
    "SIDES",
    "TRACTOR_POSE",
    "Topology",
    "Tractor",
    "Trailer",
    "Wheel",
    "axle_wheels",
    "chain_observation_fields",
    "hitch_names",
    "hitch_suffix",
    "pose_names",
    "require_size",
    "require_trailer_count",
    "trailer_body",
]

#: Largest size of a robot parameter (SI units): the slip-free model multiplies up to four
#: lengths, masses and gear ratios, which must stay far inside double precision.
MAX_MAGNITUDE = 1e6

#: The tractor's pose: P = (x, y), the midpoint of its axle [m], and its yaw theta [rad].
TRACTOR_POSE = ("x", "y", "theta")
#: The sides of an axle, in the order of the wheels (right at y = -d/2 of its axle).
SIDES = ("right", "left")


@dataclass(frozen=True)
class Wheel:
    """The properties of one axle's two wheels (Table 2): mass M_w [kg], radius r [m], spin
    inertia I_w about the axle and yaw inertia I_wd about the vertical through the wheel
    [kg m^2]."""

    mass: float
    radius: float
    spin_inertia: float
    yaw_inertia: float


@dataclass(frozen=True)
class Tractor:
    """The tractor body without its wheels: mass M_f [kg] and yaw inertia I_fd [kg m^2]
    about the vertical through P (its axle midpoint, where its centre of mass lies); its two
    driven ``wheel`` s on an axle of ``track`` d [m]."""

    mass: float
    yaw_inertia: float
    wheel: Wheel
    track: float


@dataclass(frozen=True)
class Trailer:
    """One trailer of the chain, hitched at the axle midpoint of the body before it.

    ``link_length`` a [m] is |Q_{k-1} Q_k|, from the hitch point (the axle midpoint of the
    body ahead: P for k = 0, Q_{k-1} after) to this trailer's axle midpoint Q_k; ``mu`` its
    gear coefficient, beta_k = mu_k phi_k (Eq. 4), mu_k = 1 - m_k < 1 with the gear ratio
    m_k > 0; ``mass`` M_r [kg] and ``yaw_inertia`` I_rd [kg m^2] about the vertical through
    Q_k (its centre of mass), without the wheels; its two passive ``wheel`` s on an axle of
    ``track`` d [m].
    """

    link_length: float
    mu: float
    mass: float
    yaw_inertia: float
    wheel: Wheel
    track: float


def hitch_suffix(k: int) -> str:
    """The suffix of hitch and trailer ``k``'s names: none for the first, ``_{k}`` after."""
    return "" if k == 0 else f"_{k}"


def trailer_body(k: int) -> str:
    """The name of trailer ``k``'s body: ``trailer``, then ``trailer_1``, ``trailer_2``, ..."""
    return f"trailer{hitch_suffix(k)}"


def axle_wheels(body: str) -> tuple[str, str]:
    """The wheels on ``body``'s axle, right then left: ``{body}_right``, ``{body}_left``."""
    return (f"{body}_{SIDES[0]}", f"{body}_{SIDES[1]}")


def require_size(owner: str, name: str, value: float) -> None:
    """Raise :class:`ParameterError` if the robot parameter ``value`` is larger in size than
    :data:`MAX_MAGNITUDE`."""
    if abs(value) > MAX_MAGNITUDE:
        raise ParameterError(
            f"is out of range: its size must be at most {MAX_MAGNITUDE:g} (SI units; beyond, "
            "the model's products of lengths, masses and gear ratios overflow)", owner=owner,
            field=name, value=value, valid=f"in [-{MAX_MAGNITUDE:g}, {MAX_MAGNITUDE:g}]")


def chain_observation_fields(trailers: int) -> tuple[str, ...]:
    """The observation's fields of a robot with ``trailers`` trailers
    (:meth:`Topology.observation_fields`; the names depend only on the count)."""
    hitches = [n for k in range(trailers) for n in hitch_names(k)]
    poses = [n for k in range(trailers) for n in pose_names(k)]
    return ("t", "s", "v", "omega", *hitches, *TRACTOR_POSE, *poses, "path")


def pose_names(k: int) -> tuple[str, str, str]:
    """The pose names of trailer ``k``: Q_k = (x{k}, y{k}) and its yaw theta{k}."""
    return (f"x{k}", f"y{k}", f"theta{k}")


def hitch_names(k: int) -> tuple[str, str]:
    """The angles of hitch ``k``: (phi, beta) for the first, (phi_{k}, beta_{k}) after."""
    suffix = hitch_suffix(k)
    return (f"phi{suffix}", f"beta{suffix}")


def require_trailer_count(owner: str, count: int, label: str | None = None) -> int:
    """Return ``count`` if it is a number of trailers in all (an integer >= 1: 1 is the robot
    and its own trailer), else raise :class:`ParameterError` naming ``owner``'s
    ``trailers``."""
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise ParameterError(owner=owner, field="trailers", value=count,
                             valid="an integer >= 1 (the trailers in all, 1: the robot's own)",
                             label=label)
    return count


def _check_body(owner: str, where: str, body: Tractor | Trailer) -> None:
    """Validate ``body`` (named ``where``: ``tractor`` or ``trailers[k]``) and its axle."""
    if not isinstance(body.wheel, Wheel):
        raise ParameterError("is not a Wheel", owner=owner, field=f"{where}.wheel",
                             value=body.wheel, valid="a Wheel")
    values = [(f"{where}.{f.name}", getattr(body, f.name)) for f in fields(body)
              if f.name != "wheel"]
    values += [(f"{where}.wheel.{f.name}", getattr(body.wheel, f.name))
               for f in fields(body.wheel)]
    for name, value in values:
        if name == f"{where}.mu":
            if require_finite(owner, name, value) >= 1.0:
                raise ParameterError(
                    "is out of range: must be < 1 (mu = 1 - m with the gear ratio m > 0, "
                    "Eq. 4)", owner=owner, field=name, value=value, valid="< 1")
        else:
            require_positive(owner, name, value)
        require_size(owner, name, value)


@dataclass(frozen=True)
class Topology:
    """A tractor pulling a chain of trailers (at least one); trailer 0 is hitched at the
    tractor's axle midpoint P, trailer k at the axle midpoint Q_{k-1} of trailer k - 1.

    Every value is checked on construction (lengths, masses, inertias finite and > 0, each
    mu finite and < 1, sizes at most :data:`MAX_MAGNITUDE`); an error names its body
    (``Topology.trailers[1].mu = 1.2 is out of range: must be < 1 ...``).
    """

    tractor: Tractor
    trailers: tuple[Trailer, ...]

    def __post_init__(self) -> None:
        owner = type(self).__name__
        object.__setattr__(self, "trailers", tuple(self.trailers))
        if not self.trailers:
            raise ParameterError(owner=owner, field="trailers", value=self.trailers,
                                 valid="at least one Trailer")
        if not isinstance(self.tractor, Tractor):
            raise ParameterError("is not a Tractor", owner=owner, field="tractor",
                                 value=self.tractor, valid="a Tractor")
        _check_body(owner, "tractor", self.tractor)
        for k, trailer in enumerate(self.trailers):
            if not isinstance(trailer, Trailer):
                raise ParameterError("is not a Trailer", owner=owner, field=f"trailers[{k}]",
                                     value=trailer, valid="a Trailer")
            _check_body(owner, f"trailers[{k}]", trailer)

    def axle(self, wheel: str) -> Tractor | Trailer:
        """The body whose axle carries ``wheel`` (a name of :meth:`wheels`): its ``wheel``
        and ``track`` are that wheel's."""
        wheels = self.wheels()
        if wheel not in wheels:
            raise ParameterError(owner=type(self).__name__, field="wheel", value=wheel,
                                 valid=f"one of {', '.join(wheels)}")
        k = wheels.index(wheel) // 2
        return self.tractor if k == 0 else self.trailers[k - 1]

    def trailer_pose(self, k: int) -> tuple[str, str, str]:
        """The pose names of trailer ``k`` (:func:`pose_names`)."""
        return pose_names(k)

    def hitch(self, k: int) -> tuple[str, str]:
        """The angles of hitch ``k`` (:func:`hitch_names`)."""
        return hitch_names(k)

    def trailer_poses(self) -> tuple[str, ...]:
        """Every trailer's pose names, trailer 0 first."""
        return tuple(n for k in range(len(self.trailers)) for n in self.trailer_pose(k))

    def hitches(self) -> tuple[str, ...]:
        """Every hitch's angles, the first first."""
        return tuple(n for k in range(len(self.trailers)) for n in self.hitch(k))

    def observation_fields(self) -> tuple[str, ...]:
        """The fields of the controller's observation: t, s, v, omega, the hitch angles, the
        tractor's pose, the trailers' poses and the path."""
        return chain_observation_fields(len(self.trailers))

    def base_columns(self) -> tuple[str, ...]:
        """The trajectory's base columns: t, the poses, the hitch angles, v, omega, s and the
        commanded torques T_r, T_l."""
        return ("t", *TRACTOR_POSE, *self.trailer_poses(), *self.hitches(), "v", "omega", "s",
                "T_r", "T_l")

    def wheels(self) -> tuple[str, ...]:
        """The wheels, right before left on each axle (:func:`axle_wheels`): the tractor's
        (driven), then each trailer's (:func:`trailer_body`)."""
        bodies = ("tractor", *(trailer_body(k) for k in range(len(self.trailers))))
        return tuple(w for body in bodies for w in axle_wheels(body))
