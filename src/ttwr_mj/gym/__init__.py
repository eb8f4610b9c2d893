"""Gymnasium environments (the optional extra ``[gym]``): ``ttwr_mj/PathTracking-v0``,
:class:`~ttwr_mj.gym.env.PathTrackingEnv` (``docs/gym.md``).

Importing this package registers the environment with Gymnasium, so that

    import ttwr_mj.gym
    env = gymnasium.make("ttwr_mj/PathTracking-v0", engine="mujoco", scenario="cycloid")

works; ``gymnasium.make("ttwr_mj.gym:ttwr_mj/PathTracking-v0", ...)`` imports it on the way.
(Gymnasium 1.x has no plugin entry points: it finds third-party environments only through an
import.) ``import ttwr_mj`` and ``import ttwr_mj.core`` never import Gymnasium.
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

#: The id of the path-tracking environment.
ENV_ID = "ttwr_mj/PathTracking-v0"

if ENV_ID not in registry:
    register(id=ENV_ID, entry_point="ttwr_mj.gym.env:PathTrackingEnv")
