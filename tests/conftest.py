"""The tests choose the offscreen OpenGL backend as ``ttwr-mj`` does, before any test module
imports mujoco (:func:`ttwr_mj.output.gl.choose_backend`: the user's ``MUJOCO_GL``, or egl)."""

from ttwr_mj.output.gl import choose_backend

choose_backend()
