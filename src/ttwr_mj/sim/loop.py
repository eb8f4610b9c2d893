"""The closed loop: one controller, any plant, one trajectory record; for one robot
(:func:`run_closed_loop`) and for N robots advanced together (:func:`run_batch_closed_loop`).

The two runners do the same thing in the same order, case by case: call the controller on
the measured state, record a sample every ``record_period`` (rounded to whole control
periods) and at the last step, stop at ``t_end`` or at the end of the path ``s_end``, and stop
a case whose plant fails or whose controller returns a non-finite torque, with its status and
message, its state at the failure recorded when it is one of the run
(:meth:`~ttwr_mj.plants.base.Plant.recordable`: finite, and not the reference pose MuJoCo
resets to after a warning). In a batch a stopped case is frozen while the others go on.
Samples are kept raw (:meth:`~ttwr_mj.plants.base.Plant.sample`) and decoded into rows in
chunks, so recording costs little on the per-step path. Each row holds the commanded torques
``T_r``, ``T_l`` and the torques the drives applied (:data:`APPLIED_COLUMNS`, from the plant's
motor at the row's wheel spin rates; equal to the commanded ones with ideal actuators).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ttwr_mj.core.controller import Controller
from ttwr_mj.core.errors import ParameterError
from ttwr_mj.core.motor import Envelope
from ttwr_mj.core.params import MotorParams
from ttwr_mj.core.trajectory import APPLIED_COLUMNS, SPIN_COLUMNS, Status, Trajectory
from ttwr_mj.plants.base import BatchPlant, Plant


def with_applied(data: dict[str, np.ndarray], motor: MotorParams | None) -> dict[str, np.ndarray]:
    """``data`` with the applied torques (:data:`APPLIED_COLUMNS`): the commanded T_r, T_l
    through the drives' envelope at the rows' wheel spins, or copies of them (ideal)."""
    torques = (data["T_r"], data["T_l"])
    if motor is None:
        applied = [t.copy() for t in torques]
    else:
        env = Envelope(motor)
        applied = [env.apply(t, data[c], np) for t, c in zip(torques, SPIN_COLUMNS,
                                                               strict=True)]
    return {**data, **dict(zip(APPLIED_COLUMNS, applied, strict=True))}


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
    samples: list[Any] = []
    torques: list[tuple[float, float]] = []
    status, message = Status.OK, ""
    advance, sample, isfinite = plant.advance, plant.sample, math.isfinite  # the hot loop's
    t, s, v, omega, phi = plant.measure()
    step = 0
    while True:
        torque_right, torque_left = controller(t, s, v, omega, phi)
        done = step >= n_steps or s >= s_end
        if step % n_record == 0 or done:
            samples.append(sample())
            torques.append((torque_right, torque_left))
        if done:
            break
        if not (isfinite(torque_right) and isfinite(torque_left)):
            status = Status.DIVERGED
            message = f"t = {t:.4f} s: the controller returned non-finite torques"
            break
        step += 1
        measured = advance(torque_right, torque_left, step % n_record == 0)
        if measured is None:
            status, message = plant.failure()
            if plant.recordable():
                samples.append(sample())
                torques.append((torque_right, torque_left))
            break
        t, s, v, omega, phi = measured
    table = np.column_stack([plant.decode(samples), np.array(torques, dtype=float)])
    columns = [*plant.columns, "T_r", "T_l"]
    data = {name: table[:, i].copy() for i, name in enumerate(columns)}
    return Trajectory(data=with_applied(data, plant.motor), meta=dict(meta or {}),
                      status=status, message=message)


class _Recorder:
    """Per-case sample tables in one preallocated block (columns, cases, samples).

    Samples are kept raw (:meth:`BatchPlant.sample`) and decoded ``chunk`` control periods at
    a time, so that the per-period cost of recording is one copy of the raw sample.
    """

    def __init__(self, plant: BatchPlant, cases: int, capacity: int, chunk: int = 64) -> None:
        self.plant = plant
        self.columns = [*plant.columns, "T_r", "T_l"]
        self.store = np.empty((len(self.columns), cases, capacity))
        self.count = np.zeros(cases, dtype=int)
        self.chunk = chunk
        self._pending: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []

    def add(self, mask: np.ndarray, sample: np.ndarray, tr: np.ndarray,
            tl: np.ndarray) -> None:
        """Record ``sample`` (N, K) with torques (N,) for the cases where ``mask`` is true."""
        self._pending.append((mask.copy(), sample, np.array(tr, dtype=float),
                              np.array(tl, dtype=float)))
        if len(self._pending) >= self.chunk:
            self.flush()

    def flush(self) -> None:
        """Decode the pending samples and append them to each case's table, in order."""
        if not self._pending:
            return
        masks, samples, tr, tl = (np.stack(p) for p in zip(*self._pending, strict=True))
        self._pending = []
        table = np.concatenate([self.plant.decode(samples), tr[..., None], tl[..., None]],
                               axis=-1)  # (periods, N, columns)
        at = self.count + np.cumsum(masks, axis=0) - 1  # slot of each recorded sample
        period, case = np.nonzero(masks)
        self.store[:, case, at[period, case]] = table[period, case].T
        self.count += masks.sum(axis=0)

    def data(self, case: int) -> dict[str, np.ndarray]:
        self.flush()
        k = self.count[case]
        return {name: self.store[c, case, :k] for c, name in enumerate(self.columns)}


def run_batch_closed_loop(
    plant: BatchPlant, controller: Controller, *, t_end: float, s_end: float,
    record_period: float, meta: Sequence[dict[str, Any]] | None = None,
) -> list[Trajectory]:
    """Drive the N cases of ``plant`` with ``controller`` (called on arrays) until each
    reaches t_end [s] or arc length s_end [m] or fails; one trajectory per case.

    Case by case this is :func:`run_closed_loop`: samples every
    ``record_period`` (rounded to whole control periods) and at the last step; a failure or a
    non-finite torque stops the case with its status and message, its last finite sample
    recorded. A stopped case is frozen while the others go on; the loop ends when none is
    left. ``meta`` holds one metadata dict per case.
    """
    n = plant.size
    if meta is not None and len(meta) != n:
        raise ParameterError(f"run_batch_closed_loop: {len(meta)} meta dicts for {n} cases")
    n_record = max(1, round(record_period / plant.control_period))
    n_steps = math.ceil(t_end / plant.control_period - 1e-9)
    controller.reset()
    recorder = _Recorder(plant, n, n_steps // n_record + 3)
    status = [Status.OK] * n
    message = [""] * n
    active = np.ones(n, dtype=bool)
    step = 0
    with np.errstate(all="ignore"):  # frozen and failing cases are detected per case below
        t, s, v, omega, phi = plant.measure()
        while True:
            torque_right, torque_left = controller(t, s, v, omega, phi)
            if step >= n_steps:
                done = active.copy()
            elif s.max() >= s_end:  # some case is at the end of the path (or frozen there)
                done = active & (s >= s_end)
            else:
                done = None
            ending = done is not None and bool(done.any())
            if step % n_record == 0:
                recorder.add(active, plant.sample(), torque_right, torque_left)
            elif ending:
                recorder.add(done, plant.sample(), torque_right, torque_left)
            if ending:
                active &= ~done
            if not math.isfinite((torque_right + torque_left).sum()):  # find the cases
                bad = active & ~(np.isfinite(torque_right) & np.isfinite(torque_left))
                for i in np.flatnonzero(bad):
                    status[i] = Status.DIVERGED
                    message[i] = f"t = {t:.4f} s: the controller returned non-finite torques"
                active &= ~bad
                ending = True
            if ending and not active.any():
                break
            plant.advance(torque_right, torque_left, active,
                          record_next=(step + 1) % n_record == 0)
            newly = active & plant.failed()
            if newly.any():
                recorder.add(newly & plant.recordable(), plant.sample(), torque_right,
                             torque_left)
                for i in np.flatnonzero(newly):
                    status[i], message[i] = plant.failure(int(i))
                active &= ~newly
                if not active.any():
                    break
            t, s, v, omega, phi = plant.measure()
            step += 1
    metas = meta or [{} for _ in range(n)]
    return [Trajectory(data=with_applied(recorder.data(i), plant.motor), meta=dict(metas[i]),
                       status=status[i], message=message[i]) for i in range(n)]
