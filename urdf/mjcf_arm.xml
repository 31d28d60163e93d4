<!-- A four-joint arm written by hand in MJCF (MuJoCo's format), shipped with adsmc as the
     example of an MJCF robot: a yawing base, shoulder and elbow pitch, and a prismatic
     tool slide. Each joint has rotor inertia (armature), which both Pinocchio and MuJoCo
     add to M(q), and viscous damping, which the controllers' model does not know.
     Effort limits are the joints' actuatorfrcrange. Inertias are explicit (<inertial>),
     so neither engine derives them from the geometry. SI units, angles in radians. -->
<mujoco model="mjcf_arm">
  <compiler angle="radian" autolimits="true"/>
  <option gravity="0 0 -9.81" timestep="0.001"/>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.75 0.75 0.8 1"/>
  </default>
  <worldbody>
    <body name="base" pos="0 0 0">
      <inertial pos="0 0 0.05" mass="4.0" diaginertia="0.02 0.02 0.02"/>
      <geom type="cylinder" size="0.08 0.05" pos="0 0 0.05"/>
      <body name="turret" pos="0 0 0.1">
        <joint name="base_yaw" type="hinge" axis="0 0 1" range="-3.1 3.1" armature="0.05" damping="0.4"
               actuatorfrcrange="-60 60"/>
        <inertial pos="0 0 0.06" mass="2.5" diaginertia="0.012 0.012 0.008"/>
        <geom type="cylinder" size="0.06 0.06" pos="0 0 0.06"/>
        <body name="upper_arm" pos="0 0 0.12">
          <joint name="shoulder" type="hinge" axis="0 1 0" range="-2.0 2.0" armature="0.04" damping="0.3"
                 actuatorfrcrange="-80 80"/>
          <inertial pos="0.18 0 0" quat="0.9962 0 0.0872 0" mass="2.0" diaginertia="0.003 0.025 0.026"/>
          <geom type="capsule" fromto="0 0 0 0.36 0 0" size="0.04"/>
          <body name="forearm" pos="0.36 0 0">
            <joint name="elbow" type="hinge" axis="0 1 0" range="-2.4 2.4" armature="0.02" damping="0.2"
                   actuatorfrcrange="-40 40"/>
            <inertial pos="0.14 0.01 0" mass="1.2" diaginertia="0.0015 0.009 0.0095"/>
            <geom type="capsule" fromto="0 0 0 0.28 0 0" size="0.03"/>
            <body name="slide" pos="0.28 0 0">
              <joint name="tool_slide" type="slide" axis="1 0 0" range="-0.05 0.1" armature="0.1" damping="2.0"
                     actuatorfrcrange="-30 30"/>
              <inertial pos="0.03 0 0" mass="0.4" diaginertia="0.0002 0.0004 0.0004"/>
              <geom type="box" size="0.04 0.02 0.02" pos="0.03 0 0" rgba="1 1 1 1"/>
              <site name="tool" pos="0.07 0 0"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
