"""The plants behind one interface (:mod:`~ttwr_mj.plants.base`): the slip-free analytic
plants (:mod:`~ttwr_mj.plants.analytic`, one robot and N robots side by side) and the MuJoCo
plants (:mod:`~ttwr_mj.plants.mujoco`)."""
