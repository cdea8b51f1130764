<?xml version="1.0"?>
<robot name="crazyflie2">
  <link name="base_link">
    <inertial>
      <mass value="0.027"/>
      <origin xyz="0 0 0"/>
      <inertia ixx="2.3951e-5" ixy="0.0" ixz="0.0" iyy="2.3951e-5" iyz="0.0" izz="3.2347e-5"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry>
        <mesh filename="package://crazyflie_description/meshes/crazyflie2.dae"/>
      </geometry>
    </visual>
  </link>
</robot>
