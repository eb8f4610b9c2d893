"""The offscreen OpenGL backends MuJoCo's renderer can use (``MUJOCO_GL``), and what to try
when one fails."""

from __future__ import annotations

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
