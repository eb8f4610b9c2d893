"""Posing the MuJoCo model from a trajectory (output/pose.py): a MuJoCo run's own trajectory,
posed, gives back its planar pose and its wheels' spins, against the run's live state."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from ttwr_mj.core.angles import yaw_array
from ttwr_mj.core.params import DRIVEN_WHEELS, WHEELS
from ttwr_mj.core.topology import hitch_names, pose_names
from ttwr_mj.output.pose import Poser, frame_times
from ttwr_mj.plants.mujoco import names
from ttwr_mj.sim.config import preset
from ttwr_mj.sim.run import make_plant, run_scenario
from ttwr_mj.studies.videos import FrameRecorder

T_END = 1.0  # [s]: the circle's start, speeding up to 0.5 m/s, turning (phi, beta != 0)


@pytest.fixture(scope="module")
def posed() -> dict:
    """The circle on MuJoCo for T_END, its live state kept at every recorded sample (frames
    at the record rate, 100 /s: the same control steps), and its trajectory posed on the
    model of another MuJoCo plant of the same robot."""
    circle = preset("circle")
    plant = make_plant(circle, "mujoco")
    recorder = FrameRecorder(plant, 1.0 / circle.record_period)
    traj = run_scenario(circle, "mujoco", plant=recorder, t_end=T_END)
    poser = Poser(make_plant(circle, "mujoco"))
    return {"scenario": circle, "traj": traj, "live": np.array(recorder.qpos),
            "live_t": plant.decode(recorder.samples)[:, plant.columns.index("t")],
            "poser": poser, "qpos": poser.qpos(traj.data)}


def kinematics(model: mujoco.MjModel, qpos: np.ndarray) -> dict[str, np.ndarray]:
    """P, Q, the yaws of the tractor, the link and the trailer, and the height of each
    wheel's centre, of each pose (N, nq)."""
    data = mujoco.MjData(model)
    sites = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, n)
             for n in (names.TRACTOR_SITE, names.TRAILER_SITE)]
    bodies = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, n)
              for n in (names.TRACTOR_BODY, names.LINK_BODY, names.TRAILER_BODY)]
    wheels = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, names.WHEEL_BODIES[w])
              for w in WHEELS]
    rows = []
    for q in qpos:
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        rows.append([*data.site_xpos[sites[0], :2], *data.site_xpos[sites[1], :2],
                     *(yaw_array(*data.xquat[b]) for b in bodies),
                     *data.xpos[wheels, 2]])
    x, y, x0, y0, theta, link, theta0, *heights = np.array(rows).T
    theta, link, theta0 = np.unwrap(theta), np.unwrap(link), np.unwrap(theta0)
    return {"x": x, "y": y, "x0": x0, "y0": y0, "theta": theta, "theta0": theta0,
            "phi": theta - theta0, "beta": link - theta0,
            **{f"height_{w}": h for w, h in zip(WHEELS, heights, strict=True)}}


def tilt(poser: Poser, qpos: np.ndarray) -> float:
    """The largest tilt [rad] in ``qpos`` (N, nq): the tractor's from the vertical
    (2 asin |(q_x, q_y)| of its attitude), the link's pitch and roll hinges."""
    index = poser.plant.index
    a = index.qpos(names.ROOT_JOINT)
    tractor = 2.0 * np.arcsin(np.hypot(qpos[:, a + 4], qpos[:, a + 5]))
    link = [np.abs(qpos[:, index.qpos(j)])
            for j in (names.LINK_PITCH_JOINT, names.LINK_ROLL_JOINT)]
    return float(np.max([tractor.max(), *(v.max() for v in link)]))


def test_posing_a_mujoco_run_gives_back_its_planar_pose(posed: dict) -> None:
    """x, y, yaw of P and Q, phi and beta of the posed model against the run's columns.

    The posed state differs from the run's only in what the trajectory does not hold: the
    tilts (the tractor's, the link's pitch and roll hinges), which the pose takes from the
    rest pose. A link tilted by eps brings Q a (1 - cos eps) <= a eps^2 / 2 nearer P, and a
    hinge axis tilted by eps turns a yaw by at most eps^2 / 2: with eps the largest tilt of
    either state, the tolerance is a eps^2 on Q and eps^2 on the angles, and 1e-12 for the
    rounding of coordinates of order 1 (P is set exactly: its error is rounding only)."""
    traj, poser = posed["traj"], posed["poser"]
    eps = max(tilt(poser, posed["live"]), tilt(poser, posed["qpos"][:1]))
    assert 0.0 < eps < 1e-2  # a robot on its wheels (the run tilts it by about 1e-3 rad)
    a = posed["scenario"].robot.link_length
    got = kinematics(poser.plant.model, posed["qpos"])
    for column, tol in (("x", 0.0), ("y", 0.0), ("x0", a * eps**2), ("y0", a * eps**2),
                        ("theta", eps**2), ("theta0", eps**2), ("phi", eps**2),
                        ("beta", eps**2)):
        np.testing.assert_allclose(got[column], traj[column], rtol=0.0, atol=tol + 1e-12,
                                   err_msg=column)
    assert np.ptp(traj["phi"]) > 1e-3 and np.ptp(traj["beta"]) > 1e-3  # both turned


def test_the_posed_wheels_spin_as_the_runs(posed: dict) -> None:
    """The spin angle of each wheel against the run's live wheel joints, at the same steps.

    A driven wheel's angle is the trapezoid rule on its spin rate sampled every record
    period dt: where the rate is monotone over a period, the rule errs by at most
    dt |delta omega| / 2 there (the sum over the periods bounds it). A trailer wheel's is
    the rolling distance of its centre over its rolling radius (to its contact point at
    rest, midway through the penetration): the live wheel differs by its creep, the integral
    of |long_slip| / r_rolling, by the chords of the arcs, a fraction dtheta0^2 / 24 of the
    distance, and by the change of its penetration in the run, half the largest change of its
    centre's height over r_rolling, a fraction of the angle."""
    traj, poser, live, qpos = posed["traj"], posed["poser"], posed["live"], posed["qpos"]
    np.testing.assert_allclose(posed["live_t"], traj["t"], rtol=0.0, atol=1e-12)
    index = poser.plant.index
    t = traj["t"]
    heights = kinematics(poser.plant.model, live)
    for w in WHEELS:
        adr = index.qpos(names.WHEEL_JOINTS[w])
        spun, posed_spin = live[:, adr] - live[0, adr], qpos[:, adr] - qpos[0, adr]
        if w in DRIVEN_WHEELS:
            tol = 0.5 * np.sum(np.diff(t) * np.abs(np.diff(traj[f"spin_{w}"])))
        else:
            radius = poser.rolling_radius[w]
            slip = np.abs(traj[f"long_slip_{w}"])  # its integral by the trapezoid rule
            creep = np.sum(np.diff(t) * (slip[1:] + slip[:-1]) / 2.0) / radius
            rest = kinematics(poser.plant.model, poser.rest[None])[f"height_{w}"][0]
            sink = 0.5 * np.abs(heights[f"height_{w}"] - rest).max() / radius
            chords = np.max(np.diff(traj["theta0"]) ** 2) / 24.0
            tol = creep + np.abs(spun).max() * (chords + sink)
        assert np.abs(spun).max() > 20.0 * tol  # the wheel turned, by more than the tolerance
        np.testing.assert_allclose(posed_spin, spun, rtol=0.0, atol=tol, err_msg=w)


def test_the_frames_of_a_posed_run_are_a_recorded_runs(posed: dict) -> None:
    """At the record rate the frames fall on the samples: one per sample, at the same times,
    with the columns given back; at 30 /s the frame times of the video recorder (k / 30 up to
    half a control period past the last sample)."""
    traj, poser = posed["traj"], posed["poser"]
    fps = 1.0 / posed["scenario"].record_period
    recording = poser.recording(traj.data, traj.status, traj.message, fps)
    assert len(recording) == len(traj)
    np.testing.assert_allclose(recording.data["t"], traj["t"], rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(recording.data["x0"], traj["x0"], rtol=0.0, atol=1e-12)
    np.testing.assert_allclose(recording.qpos, posed["qpos"], rtol=0.0, atol=1e-9)
    assert (recording.status, recording.message) == (traj.status, traj.message)
    dt = posed["scenario"].control_period
    np.testing.assert_array_equal(frame_times(0.5, 30.0, dt), np.arange(16) / 30.0)
    np.testing.assert_array_equal(frame_times(0.5 - 0.4 * dt, 30.0, dt), np.arange(16) / 30.0)
    assert len(frame_times(0.5 - 0.6 * dt, 30.0, dt)) == 15



def chain_kinematics(poser: Poser, qpos: np.ndarray, count: int) -> dict[str, np.ndarray]:
    """The pose columns of a chain of ``count`` trailers read off the model's sites and
    bodies in each pose (N, nq): P and the tractor's yaw, each Q_k and trailer yaw, each
    hitch's phi_k (the yaw ahead minus the trailer's) and beta_k (its link's yaw minus the
    trailer's); yaws unwrapped."""
    model, index = poser.plant.model, poser.plant.index
    chain = [names.trailer_names(k) for k in range(count)]
    sites = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, n)
             for n in (names.TRACTOR_SITE, *(t.site for t in chain))]
    bodies = [index.body(names.TRACTOR_BODY),
              *(index.body(n) for t in chain for n in (t.link, t.body))]
    data = mujoco.MjData(model)
    rows = []
    for q in qpos:
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        rows.append([*data.site_xpos[sites, :2].ravel(),
                     *(yaw_array(*data.xquat[b]) for b in bodies)])
    columns = np.array(rows).T
    xy, yaws = columns[:2 * len(sites)], np.unwrap(columns[2 * len(sites):], axis=1)
    got = {"x": xy[0], "y": xy[1], "theta": yaws[0]}
    ahead = yaws[0]
    for k in range(count):
        (x, y, theta), (phi, beta) = pose_names(k), hitch_names(k)
        link, yaw = yaws[1 + 2 * k], yaws[2 + 2 * k]
        got.update({x: xy[2 + 2 * k], y: xy[3 + 2 * k], theta: yaw, phi: ahead - yaw,
                    beta: link - yaw})
        ahead = yaw
    return got


def test_posing_a_trains_run_gives_back_each_trailers_planar_pose() -> None:
    """A three-trailer train's slip-free run on the circle (turning: every hitch bends),
    posed on the MuJoCo model of the chain: each trailer's Q_k and yaw, its hitch's phi_k and
    beta_k, read off the model's sites and bodies, against the run's columns.

    The posed state differs from the slip-free one only by the rest pose's tilts (the
    tractor's, each link's pitch and roll hinges; eps the largest). A hinge axis tilted by
    eps turns a yaw by at most eps^2 / 2, and a hitch has two (the link's, the trailer's):
    trailer k's yaw, k + 1 hitches after the tractor's, is off by at most (k + 1) eps^2, its
    link's by (k + 1/2) eps^2, so phi_k (a difference of two yaws) and beta_k by at most
    (2k + 2) eps^2. A link tilted by eps is a (1 - cos eps) <= a eps^2 / 2 shorter and turned
    by its yaw's error: Q_k, k + 1 links behind P, is off by at most
    sum_{j <= k} a (1/2 + j + 1) eps^2 = a (k + 1)(k + 3) / 2 eps^2; 1e-12 for the rounding
    of coordinates of order 1 (P is set exactly)."""
    circle = preset("circle")
    count = 3
    train = circle.with_trailer_count(count)
    traj = run_scenario(train, "analytic", t_end=T_END)
    poser = Poser(make_plant(train, "mujoco"))
    qpos = poser.qpos(traj.data)
    index = poser.plant.index
    a = index.qpos(names.ROOT_JOINT)
    hinges = [index.qpos(j) for k in range(count)
              for j in (names.trailer_names(k).link_pitch, names.trailer_names(k).link_roll)]
    eps = max(2.0 * np.arcsin(np.hypot(*qpos[0, a + 4:a + 6])), *np.abs(qpos[0, hinges]))
    assert eps < 1e-2  # a robot on its wheels
    got = chain_kinematics(poser, qpos, count)
    for column in ("x", "y"):
        np.testing.assert_allclose(got[column], traj[column], rtol=0.0, atol=1e-12)
    link = circle.robot.link_length
    for k in range(count):
        (x, y, theta), (phi, beta) = pose_names(k), hitch_names(k)
        for column, tol in ((x, link * (k + 1) * (k + 3) / 2 * eps**2),
                            (y, link * (k + 1) * (k + 3) / 2 * eps**2),
                            (theta, (k + 1) * eps**2), (phi, (2 * k + 2) * eps**2),
                            (beta, (2 * k + 2) * eps**2)):
            np.testing.assert_allclose(got[column], np.unwrap(traj[column]), rtol=0.0,
                                       atol=tol + 1e-12, err_msg=column)
        assert np.ptp(traj[phi]) > 1e-3 and np.ptp(traj[beta]) > 1e-3  # the hitch bent
