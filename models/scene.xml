<!--
  Scene for the TTWR: floor, light, cameras and the offscreen buffer (Menagerie layout).
  The robot is in ttwr.xml. The floor is 50 m x 50 m (half-size 25 m), enough for paths of
  about 20 m from the origin in any direction.
-->
<mujoco model="ttwr scene">
  <include file="ttwr.xml"/>

  <statistic center="0 0 0.1" extent="1.5"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <rgba haze="0.15 0.25 0.35 1"/>
    <global azimuth="120" elevation="-25" offwidth="1920" offheight="1080"/>
  </visual>

  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="512"
             height="3072"/>
    <texture type="2d" name="groundplane" builtin="checker" mark="edge" rgb1="0.2 0.3 0.4"
             rgb2="0.1 0.2 0.3" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="groundplane" texture="groundplane" texuniform="true" texrepeat="2 2"
              reflectance="0.2"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 0 10" dir="0 0 -1" directional="true"/>
    <!-- Floor: contype 1 / conaffinity 0 touches the robot's collision geoms (conaffinity 1).
         Priority 2, above the wheels' 1 and below the casters' 3: a wheel-floor contact takes
         the floor's friction, condim, solref and solimp (those of the wheels' contact
         settings), so ground patches (geoms beside it, built by build_model) can have their
         own friction. -->
    <geom name="floor" type="plane" size="25 25 0.05" material="groundplane" contype="1"
          conaffinity="0" condim="3" priority="2" friction="1 0.005 0.0001" solref="0.002 1"
          solimp="0.001 0.001 0.001 0.5 2"/>
    <!-- fixed view of the central 10 m x 10 m, looking down from the south-west -->
    <camera name="overview" pos="-6 -8 9" xyaxes="0.8 -0.6 0 0.36 0.48 0.8"/>
  </worldbody>
  <contact>
    <!-- Each wheel touches the ground through explicit pairs (README, step 12), so that its
         friction rows have a reference of their own (solreffriction): impedance d = 0.001
         (solimp), normal rows solref 2 ms, friction rows b_f = 2 / (d 1.9 s) = 1053 1/s.
         build_model writes them from MujocoSettings and adds a pair per wheel and ground
         patch; the excludes remove the wheels' automatic contacts with the ground. -->
    <pair name="floor_tractor_right" geom1="floor" geom2="tractor_right_tire" condim="3"
          friction="1 1 0.005 0.0001 0.0001" solref="0.002 1" solreffriction="1.9 1"
          solimp="0.001 0.001 0.001 0.5 2"/>
    <pair name="floor_tractor_left" geom1="floor" geom2="tractor_left_tire" condim="3"
          friction="1 1 0.005 0.0001 0.0001" solref="0.002 1" solreffriction="1.9 1"
          solimp="0.001 0.001 0.001 0.5 2"/>
    <pair name="floor_trailer_right" geom1="floor" geom2="trailer_right_tire" condim="3"
          friction="1 1 0.005 0.0001 0.0001" solref="0.002 1" solreffriction="1.9 1"
          solimp="0.001 0.001 0.001 0.5 2"/>
    <pair name="floor_trailer_left" geom1="floor" geom2="trailer_left_tire" condim="3"
          friction="1 1 0.005 0.0001 0.0001" solref="0.002 1" solreffriction="1.9 1"
          solimp="0.001 0.001 0.001 0.5 2"/>
    <exclude body1="world" body2="tractor_right_wheel"/>
    <exclude body1="world" body2="tractor_left_wheel"/>
    <exclude body1="world" body2="trailer_right_wheel"/>
    <exclude body1="world" body2="trailer_left_wheel"/>
  </contact>
</mujoco>
