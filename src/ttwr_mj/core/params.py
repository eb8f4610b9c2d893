"""Parameters of the robot, the controller, the ground and the MuJoCo simulation.

Frozen dataclasses in SI units (m, kg, kg m^2, s, rad), validated on construction: a bad value
raises :class:`~ttwr_mj.core.errors.ParameterError` naming the parameter, the value and the valid
range. Change one with :func:`dataclasses.replace`, which validates again.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any

from ttwr_mj.core.errors import ParameterError, require_finite, require_positive, require_range
from ttwr_mj.core.topology import (
    MAX_MAGNITUDE,
    Topology,
    Tractor,
    Trailer,
    Wheel,
    require_size,
)

__all__ = [
    "ACTUATORS",
    "ALLOCATIONS",
    "CONES",
    "DRIVEN_WHEELS",
    "INTEGRATORS",
    "MAX_FRICTION_DAMPING_STEP",
    "MAX_MAGNITUDE",
    "MIN_FRICTION",
    "WHEELS",
    "WHEEL_SHAPES",
    "Ground",
    "GroundPatch",
    "MotorParams",
    "MujocoSettings",
    "PaperGains",
    "RobotParams",
    "require_friction",
]

#: The smallest friction coefficient MuJoCo honours (``mjMINMU``): it silently raises any
#: smaller contact friction to this value, so the parameters refuse it.
MIN_FRICTION = 1e-5


@dataclass(frozen=True)
class RobotParams:
    """Physical parameters of the TTWR (Table 1 and Table 2 of the paper).

    The steering coefficient ``mu`` realises beta = mu * phi (Eq. 4) with the gear ratio
    m = 1 - mu > 0, hence mu < 1. Masses and inertias are those of the slip-free model: each
    body's centre of mass lies on its axle midpoint (P for the tractor, Q for the trailer).
    """

    wheel_mass: float = 2.0  # M_w [kg], Table 2
    tractor_mass: float = 6.0  # M_f [kg], tractor without wheels, Table 2
    trailer_mass: float = 6.0  # M_r [kg], trailer without wheels, Table 2
    wheel_radius: float = 0.1  # r [m], Table 2
    track: float = 0.2  # d [m], distance between the two wheels of an axle, Table 2
    wheel_spin_inertia: float = 0.010  # I_w [kg m^2], about the wheel axis, Table 2
    wheel_yaw_inertia: float = 0.005  # I_wd [kg m^2], about the vertical through the wheel, Table 2
    tractor_yaw_inertia: float = 0.020  # I_fd [kg m^2], about the vertical through P, Table 2
    trailer_yaw_inertia: float = 0.020  # I_rd [kg m^2], about the vertical through Q, Table 2
    link_length: float = 0.2  # a [m], |PQ|, Section 6.1
    mu: float = 0.0  # steering angle coefficient, beta = mu * phi, Eq. 4

    def __post_init__(self) -> None:
        owner = type(self).__name__
        for f in fields(self):
            if f.name == "mu":
                continue
            require_positive(owner, f.name, getattr(self, f.name))
        mu = require_finite(owner, "mu", self.mu)
        if mu >= 1.0:
            raise ParameterError(
                "is out of range: must be < 1 (mu = 1 - m with the gear ratio m > 0, Eq. 4)",
                owner=owner, field="mu", value=self.mu, valid="< 1")
        for f in fields(self):
            require_size(owner, f.name, getattr(self, f.name))

    @property
    def gear_ratio(self) -> float:
        """The gear ratio m = 1 - mu of Fig. 1(c) (dimensionless, > 0)."""
        return 1.0 - self.mu

    @classmethod
    def from_gear_ratio(cls, m: float, **kwargs: Any) -> RobotParams:
        """Build from the gear ratio m > 0 instead of mu (mu = 1 - m, Eq. 4)."""
        m = require_finite(cls.__name__, "gear_ratio", m)
        if m <= 0.0:
            raise ParameterError("is out of range: must be > 0 (Eq. 4)", owner=cls.__name__,
                                 field="gear_ratio", value=m, valid="> 0")
        return cls(mu=1.0 - m, **kwargs)

    @property
    def topology(self) -> Topology:
        """The robot as a tractor and its one trailer (:class:`ttwr_mj.core.topology.Topology`),
        every value exactly this one's: both axles carry the same wheels and track."""
        wheel = Wheel(mass=self.wheel_mass, radius=self.wheel_radius,
                      spin_inertia=self.wheel_spin_inertia, yaw_inertia=self.wheel_yaw_inertia)
        return Topology(
            tractor=Tractor(mass=self.tractor_mass, yaw_inertia=self.tractor_yaw_inertia,
                            wheel=wheel, track=self.track),
            trailers=(Trailer(link_length=self.link_length, mu=self.mu, mass=self.trailer_mass,
                              yaw_inertia=self.trailer_yaw_inertia, wheel=wheel,
                              track=self.track),))

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


#: The robot's four wheels (:meth:`ttwr_mj.core.topology.Topology.wheels` of the one-trailer
#: robot); "right" is at y = -d/2 of its axle. Per-wheel trajectory columns
#: (``lat_slip_<wheel>`` ...) and MJCF names follow this order.
WHEELS = RobotParams().topology.wheels()
#: The two driven wheels (one motor each), in the order of the torques (T_r, T_l).
DRIVEN_WHEELS = WHEELS[:2]


#: Torque allocations of the controller under saturation (:class:`PaperGains`).
ALLOCATIONS = ("wheel", "steering")


@dataclass(frozen=True)
class PaperGains:
    """Gains of the LQR tangential controller and the integral sliding mode yaw controller.

    ``q_s``, ``q_v`` are the diagonal of Q and ``w_c`` the control weight in Eq. 23;
    ``gamma``, ``epsilon``, ``lam`` (lambda), ``zeta`` are those of Eq. 25-26 (Table 2).
    Q and w_c are not given in the paper: see ``docs/choices.md``.
    """

    gamma: float = 0.1  # Eq. 26, Table 2
    epsilon: float = 0.3  # Eq. 26, Table 2
    lam: float = 40.0  # lambda of Eq. 25, Table 2
    zeta: float = 1.0  # Eq. 26, Table 2
    q_s: float = 1.0  # Q[0, 0] of Eq. 23 [1/m^2 weight on the arc-length error], our choice
    q_v: float = 100.0  # Q[1, 1] of Eq. 23, weight on the speed error, our choice
    w_c: float = 1.0  # w_c of Eq. 23, weight on h_1, our choice
    # Under saturation (docs/choices.md, "The controller under saturation"); with ideal
    # actuators neither changes anything:
    anti_windup: bool = False  # hold the integral parts while the drives saturate
    allocation: str = "wheel"  # "wheel": each drive clips its own torque (as printed);
    #                            "steering": keep the torque difference before the sum

    def __post_init__(self) -> None:
        owner = type(self).__name__
        for f in fields(self):
            if f.name not in ("anti_windup", "allocation"):
                require_positive(owner, f.name, getattr(self, f.name))
        if not isinstance(self.anti_windup, bool):
            raise ParameterError("must be true or false", owner=owner, field="anti_windup",
                                 value=self.anti_windup, valid="true or false")
        if self.allocation not in ALLOCATIONS:
            raise ParameterError(f"is not one of {', '.join(ALLOCATIONS)}", owner=owner,
                                 field="allocation", value=self.allocation,
                                 valid=f"one of {', '.join(ALLOCATIONS)}")

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


INTEGRATORS = ("Euler", "implicitfast", "implicit", "RK4")
CONES = ("elliptic", "pyramidal")
WHEEL_SHAPES = ("ellipsoid", "sphere", "cylinder")


#: The impedance range MuJoCo honours (mjMINIMP, mjMAXIMP): it clamps solimp to it silently.
MIN_IMPEDANCE, MAX_IMPEDANCE = 1e-4, 0.9999
#: Largest b_f x timestep of the wheel contacts' friction rows: their reference makes the slip
#: u_{k+1} = (1 - b_f dt) u_k in a step, stable up to 2 (measured: stable at 2.0, unstable at
#: 2.6; models/README.md step 12).
MAX_FRICTION_DAMPING_STEP = 2.0


@dataclass(frozen=True)
class MujocoSettings:
    """Every setting of the MuJoCo plant; recorded with the results it produced.

    The ground it drives on is not a setting of the plant: it is :class:`Ground` (the
    scenario's ``ground``), whose friction the contacts use exactly (the model gives the
    wheels contact priority so the combined value is exactly that one).
    ``contact_timeconst`` and ``equality_timeconst`` are the first element of solref.
    The wheel-ground contacts (explicit pairs, ``models/README.md`` step 12) have the
    impedance ``contact_impedance`` (solimp d0 = dmax = d) and friction rows of their own:
    their reference acceleration is -``friction_damping`` x the slip velocity (solreffriction
    = (2 / (d b_f), 1)). A small d keeps a skidding wheel on the ground and a b_f near 1 / dt
    keeps the rolling slip floor low (step 13); ``impratio`` makes the friction rows that
    much harder than the soft normal ones.
    ``tractor_com_x`` and ``tractor_com_y`` place the tractor body's centre of mass off P
    (forward and to the left, in the tractor frame), with its yaw inertia about P kept at
    ``RobotParams.tractor_yaw_inertia``: a mass distribution the slip-free model does not
    know (its centre of mass is at P, the default).
    """

    timestep: float = 0.001  # [s]
    integrator: str = "implicitfast"
    cone: str = "elliptic"
    impratio: float = 1e5  # friction rows 1e5 x harder than the normal (README step 13)
    contact_timeconst: float = 0.002  # [s] solref[0] of the wheel contacts (normal rows)
    contact_dampratio: float = 1.0  # solref[1] of the wheel contacts
    contact_impedance: float = 0.001  # d: solimp d0 = dmax of the wheel contacts (step 12)
    friction_damping: float = 2.0 / (0.95 * 0.002)  # b_f [1/s] of the friction rows (step 12)
    equality_timeconst: float = 0.002  # [s] solref[0] of the gear equality
    equality_dampratio: float = 1.0
    wheel_shape: str = "ellipsoid"
    wheel_width: float = 0.02  # [m] thickness of a wheel (visual, and the ellipsoid's thin axis)
    control_substeps: int = 2  # physics steps per control period (2 ms: docs/choices.md)
    solver_iterations: int = 100
    solver_tolerance: float = 1e-10
    tractor_com_x: float = 0.0  # [m] tractor body COM ahead of P (models/README.md, step 6)
    tractor_com_y: float = 0.0  # [m] tractor body COM left of P

    def __post_init__(self) -> None:
        owner = type(self).__name__
        for name in ("tractor_com_x", "tractor_com_y"):
            require_finite(owner, name, getattr(self, name))
        for name in ("timestep", "impratio", "contact_timeconst",
                     "contact_dampratio", "equality_timeconst", "equality_dampratio",
                     "wheel_width", "solver_tolerance", "friction_damping"):
            require_positive(owner, name, getattr(self, name))
        require_range(owner, "impratio", self.impratio, 1.0)
        # MuJoCo clamps an impedance to [mjMINIMP, mjMAXIMP] = [1e-4, 0.9999]
        require_range(owner, "contact_impedance", self.contact_impedance, MIN_IMPEDANCE,
                      MAX_IMPEDANCE)
        for name, allowed in (("integrator", INTEGRATORS), ("cone", CONES),
                              ("wheel_shape", WHEEL_SHAPES)):
            value = getattr(self, name)
            if value not in allowed:
                raise ParameterError(f"is not one of {', '.join(allowed)}", owner=owner,
                                     field=name, value=value,
                                     valid=f"one of {', '.join(allowed)}")
        for name in ("control_substeps", "solver_iterations"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ParameterError("must be an integer >= 1", owner=owner, field=name,
                                     value=value, valid="an integer >= 1")
        if self.timestep > 0.01:
            raise ParameterError("is out of range: must be in (0, 0.01] s", owner=owner,
                                 field="timestep", value=self.timestep, valid="in (0, 0.01]")
        if self.cone == "pyramidal":
            # MuJoCo ignores solreffriction with pyramidal cones: every row of the contact
            # takes b = 2 / (d tc) from solref (tc clamped to >= 2 timesteps)
            tc = max(self.contact_timeconst, 2.0 * self.timestep)
            damping = 2.0 / (self.contact_impedance * tc)
            if damping * self.timestep > MAX_FRICTION_DAMPING_STEP:
                raise ParameterError(
                    "needs contact_impedance x max(contact_timeconst, 2 timestep) >= timestep "
                    "(its rows take the damping 2 / (d tc) of solref, which must be <= "
                    f"{MAX_FRICTION_DAMPING_STEP:g} / timestep); contact_impedance = "
                    f"{self.contact_impedance!r} gives {damping:.4g} 1/s at timestep = "
                    f"{self.timestep!r} s", owner=owner, field="cone", value=self.cone)
        if self.friction_damping * self.timestep > MAX_FRICTION_DAMPING_STEP:
            raise ParameterError(
                f"1/s is out of range at timestep = {self.timestep!r} s: friction_damping x "
                f"timestep must be <= {MAX_FRICTION_DAMPING_STEP:g} (the friction rows' "
                "velocity servo u' = -b_f u, stepped explicitly, is unstable above 2; "
                "models/README.md step 12)", owner=owner, field="friction_damping",
                value=self.friction_damping,
                valid=f"<= {MAX_FRICTION_DAMPING_STEP:g} / timestep")

    @property
    def control_period(self) -> float:
        """Control period [s]: ``control_substeps`` physics steps."""
        return self.timestep * self.control_substeps

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)



def require_friction(owner: str, name: str, value: float) -> float:
    """Return ``value`` if it is a friction coefficient MuJoCo honours as given (finite, in
    [:data:`MIN_FRICTION`, :data:`MAX_MAGNITUDE`]), else raise ParameterError."""
    value = require_finite(owner, name, value)
    if value < MIN_FRICTION:
        raise ParameterError(
            f"is out of range: must be >= {MIN_FRICTION:g} (MuJoCo's smallest friction, "
            "mjMINMU: it would silently use that instead)", owner=owner, field=name,
            value=value, valid=f">= {MIN_FRICTION:g}")
    if value > MAX_MAGNITUDE:
        raise ParameterError(
            f"is out of range: must be <= {MAX_MAGNITUDE:g} (beyond, the contact solver's "
            "friction forces overflow)", owner=owner, field=name, value=value,
            valid=f"<= {MAX_MAGNITUDE:g}")
    return value


#: How a run's wheels are driven: ``motor`` (:class:`MotorParams`, the default) or ``ideal``
#: (the paper's unlimited torque sources).
ACTUATORS = ("motor", "ideal")


@dataclass(frozen=True)
class MotorParams:
    """The drive of each driven wheel: a brushed DC motor behind a gearbox, fed by a
    torque-controlled (current-controlled) drive from a fixed supply (``docs/choices.md``,
    "Motors"; ``models/README.md``, step 14).

    Inside its envelope the drive delivers the commanded wheel torque exactly; outside it
    saturates (:mod:`ttwr_mj.core.motor`). The envelope at wheel speed w [rad/s] is the
    current limit, |T| <= N K I_max, and the supply voltage, |R i + N K w| <= V, which
    back-EMF turns into the torque-speed line T <= N K (V - N K w) / R (and its mirror).

    Defaults: a 24 V brushed DC motor of about 150 W (torque constant 25 mN m/A, terminal
    resistance 0.3 ohm: datasheets of 24 V motors of that power give about 30 mN m/A and
    0.3 ohm, e.g. the Maxon RE 40), a 30:1 planetary gearbox, and a drive current limit of
    3.4 A (below such a motor's continuous current of about 5 A). At the wheel:
    2.55 N m per wheel (5.1 N m for both, under the 7.0 N m at which the driven wheels slip
    at friction 1 and the 7.05 N m at which the front caster unloads, models/README.md
    step 5), full torque up to 30.6 rad/s and no-load speed 32 rad/s (3.2 m/s rim speed:
    2.3 times the paper's top speed of 1.36 m/s). The paper's scenarios ask for at most
    2.08 N m per wheel at friction 1 (the cycloid's start), so the defaults never bind
    there.

    Not modelled: gearbox losses and the rotor's inertia. A rotor of 1e-5 kg m^2 reflects
    N^2 1e-5 = 9e-3 kg m^2 through 30:1, the size of Table 2's I_w = 0.01 kg m^2 itself: a
    separate rotor term would change the runs even where no limit binds, so I_w is taken as
    the whole inertia that spins with the wheel (wheel, gearbox and rotor).
    """

    voltage: float = 24.0  # V [V], supply of the drive
    torque_constant: float = 0.025  # K [N m/A] = back-EMF constant [V s/rad], motor side
    resistance: float = 0.3  # R [ohm], terminal resistance
    current_limit: float = 3.4  # I_max [A], the drive's current limit
    gear_ratio: float = 30.0  # N: motor turns per wheel turn (1: direct drive)

    def __post_init__(self) -> None:
        owner = type(self).__name__
        for f in fields(self):
            require_positive(owner, f.name, getattr(self, f.name))

    @property
    def wheel_torque_constant(self) -> float:
        """k = N K [N m/A]: wheel torque per ampere, and back-EMF per wheel rad/s [V s/rad]."""
        return self.gear_ratio * self.torque_constant

    @property
    def torque_limit(self) -> float:
        """k I_max [N m]: the largest wheel torque the drive delivers."""
        return self.wheel_torque_constant * self.current_limit

    @property
    def no_load_speed(self) -> float:
        """V / k [rad/s]: the wheel speed at which back-EMF equals the supply."""
        return self.voltage / self.wheel_torque_constant

    @property
    def stall_torque(self) -> float:
        """k V / R [N m]: the wheel torque at rest at full voltage, without the current
        limit (the end of the torque-speed line)."""
        return self.wheel_torque_constant * self.voltage / self.resistance

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


@dataclass(frozen=True)
class GroundPatch:
    """A rectangle of the floor with its own friction (scenario files: ``[[ground.patches]]``).

    ``center`` (x, y) [m] in the world frame, ``size`` (full lengths along the patch's own x
    and y) [m], ``yaw`` [rad] of its x axis, ``friction`` its sliding friction coefficient.
    Where patches overlap, the later one in the list lies on top: a wheel on the overlap
    touches only the later patch (:mod:`ttwr_mj.core.ground`). The slip-free analytic plant
    ignores patches; the MuJoCo plant builds each as a thin mat on the floor.
    """

    center: tuple[float, float]
    size: tuple[float, float]
    friction: float
    yaw: float = 0.0

    def __post_init__(self) -> None:
        owner = type(self).__name__
        for name in ("center", "size"):
            value = getattr(self, name)
            if not isinstance(value, tuple | list) or len(value) != 2:
                raise ParameterError("must be a pair [x, y] of numbers", owner=owner,
                                     field=name, value=value, valid="a pair [x, y] of numbers")
            object.__setattr__(self, name, tuple(
                require_finite(owner, f"{name}[{i}]", v) for i, v in enumerate(value)))
        for i, v in enumerate(self.size):
            require_positive(owner, f"size[{i}]", v)
        require_friction(owner, "friction", self.friction)
        object.__setattr__(self, "yaw", require_finite(owner, "yaw", self.yaw))
        object.__setattr__(self, "friction", float(self.friction))

    def to_dict(self) -> dict[str, Any]:
        return {"center": list(self.center), "size": list(self.size), "yaw": self.yaw,
                "friction": self.friction}


@dataclass(frozen=True)
class Ground:
    """The ground a run drives on, the same for every plant (scenario files: ``[ground]``).

    ``friction`` is the floor's ground-wheel sliding friction coefficient, ``patches`` the
    rectangles that lie on it with frictions of their own (:class:`GroundPatch`; the later
    one on top). A plant without contacts (the slip-free analytic plant) ignores the ground;
    one whose capabilities lack ``patches`` refuses a ground with patches
    (:mod:`ttwr_mj.sim.engines`).
    """

    friction: float = 1.0  # floor-wheel sliding friction coefficient
    patches: tuple[GroundPatch, ...] = ()

    def __post_init__(self) -> None:
        owner = type(self).__name__
        require_positive(owner, "friction", self.friction)
        require_friction(owner, "friction", self.friction)
        object.__setattr__(self, "patches", tuple(self.patches))
        for patch in self.patches:
            if not isinstance(patch, GroundPatch):
                raise ParameterError(f"{owner}.patches: {patch!r} is not a GroundPatch")

    def to_dict(self) -> dict[str, Any]:
        return {"friction": self.friction, "patches": [p.to_dict() for p in self.patches]}
