"""The MJCF models of the TTWR (Menagerie layout: ``ttwr.xml`` the robot, ``scene.xml`` the
scene), shipped as the package data ``ttwr_mj.models``."""
