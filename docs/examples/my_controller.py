"""An example controller to copy: pure-pursuit steering with proportional speed and yaw-rate
loops, inside the drives' torque limit.

A controller is a class with ``reset(scenario)`` and ``__call__(obs) -> (T_r, T_l)`` [N m]
(``docs/controllers.md``). Drive the robot with it from the command line:

    ttwr-mj simulate --controller docs/examples/my_controller.py:PurePursuit

or name it in a scenario file, with keyword arguments for its constructor:

    [controller]
    class = "my_controller.py:PurePursuit"   # relative to the scenario file
    lookahead = 0.4

Pure pursuit (Coulter 1992, "Implementation of the pure pursuit path tracking algorithm",
CMU-RI-TR-92-01) steers P along the circle through the path point ``lookahead`` metres ahead
of P's nearest point: curvature 2 y_g / |g|^2 for the goal g in the tractor frame.
"""

import math


class PurePursuit:
    """Pure pursuit at a constant cruise speed.

    Parameters
    ----------
    lookahead:
        Distance [m] along the path from P's nearest point to the goal point.
    speed:
        Cruise speed [m/s], reached with the acceleration ``accel`` [m/s^2] and kept until
        the path's end.
    k_v, k_w:
        Proportional gains of the speed [N m s/m] and yaw-rate [N m s/rad] loops.
    """

    def __init__(self, lookahead=0.3, speed=0.8, accel=1.0, k_v=40.0, k_w=4.0):
        if lookahead <= 0.0 or speed <= 0.0 or accel <= 0.0:
            raise ValueError("lookahead, speed and accel must be > 0")
        self.lookahead, self.speed, self.accel = lookahead, speed, accel
        self.k_v, self.k_w = k_v, k_w

    def reset(self, scenario):
        # the drives' torque limit (None: the paper's ideal torque sources, no limit)
        drive = scenario.drive
        self.limit = math.inf if drive is None else drive.torque_limit

    def __call__(self, obs):
        path = obs.path
        _, s_near = path.nearest([[obs.x, obs.y]])
        gx, gy = path.position(min(float(s_near[0]) + self.lookahead, path.length))
        dx, dy = gx - obs.x, gy - obs.y
        goal_y = -math.sin(obs.theta) * dx + math.cos(obs.theta) * dy  # left of the tractor
        curvature = 2.0 * goal_y / max(dx * dx + dy * dy, 1e-6)
        v_ref = min(self.speed, self.accel * obs.t)
        total = self.k_v * (v_ref - obs.v)  # T_r + T_l
        diff = self.k_w * (curvature * v_ref - obs.omega)  # T_r - T_l
        clip = lambda torque: max(-self.limit, min(self.limit, torque))  # noqa: E731
        return clip(0.5 * (total + diff)), clip(0.5 * (total - diff))
