"""The offscreen OpenGL backends MuJoCo's renderer can use (``MUJOCO_GL``), and what to try
when one fails."""

from __future__ import annotations

import os
import subprocess
import sys

#: Offscreen backends and what each needs.
OFFSCREEN = {
    "egl": "a GPU driver or Mesa's llvmpipe",
    "osmesa": "Mesa's software renderer",
}


def advice(backend: str) -> str:
    """What to try after ``MUJOCO_GL=backend`` failed: the other offscreen backends, never the
    one that failed (``set MUJOCO_GL=egl (a GPU driver or Mesa's llvmpipe)``)."""
    return "set " + " or ".join(f"MUJOCO_GL={name} ({needs})"
                                for name, needs in OFFSCREEN.items() if name != backend)


#: The backend ``ttwr-mj`` uses where ``MUJOCO_GL`` names none.
DEFAULT = "egl"
#: A tiny offscreen render, the check of :func:`probe`.
_PROBE = ("import mujoco; "
          "mujoco.Renderer(mujoco.MjModel.from_xml_string('<mujoco/>'), 16, 16).render()")


def choose_backend() -> str:
    """Set ``MUJOCO_GL`` to :data:`DEFAULT` where it names no backend, as ``ttwr-mj`` and the
    tests do before mujoco is imported (mujoco picks its backend then: without it, glfw,
    which needs a display); return the backend."""
    return os.environ.setdefault("MUJOCO_GL", DEFAULT)


def probe() -> str | None:
    """None if a tiny offscreen render works with the chosen backend (in a new process: the
    backend is fixed when mujoco is imported), else the last line of its error."""
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", DEFAULT)}
    done = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True,
                          text=True, timeout=120)
    if done.returncode == 0:
        return None
    return (done.stderr.strip().splitlines() or ["no message"])[-1]
