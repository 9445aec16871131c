<?xml version="1.0"?>
<!-- KUKA KR 6 R900 sixx (KR AGILUS), written for cellpath from the published dimensions
     (KUKA data sheet: A1 axis 400 mm above the mounting face, A2 offset 25 mm, A2-A3 455 mm,
     A3-A4 offset 35 mm, A4/A5 420 mm, A5-flange 80 mm) and axis data (ranges, speeds).
     Frames follow the ROS-Industrial convention: x forward, z up, all joints zero with the
     arm stretched forward; tool0 is the mounting flange (ISO 9409), its z axis out of the
     flange. Units: metres, radians, radians per second. Effort is not modelled (0).
     Meshes: scripts/gen-meshes (metres, in each link frame). -->
<robot name="kuka_kr6_r900">
  <link name="base_link">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://cellpath_meshes/kr6_r900/base_link.stl"/></geometry>
      <material name="kuka_black"><color rgba="0.1 0.1 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://cellpath_meshes/kr6_r900/base_link.stl"/></geometry>
    </collision>
  </link>
  <link name="link_1">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://cellpath_meshes/kr6_r900/link_1.stl"/></geometry>
      <material name="kuka_orange"><color rgba="0.97 0.46 0.0 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://cellpath_meshes/kr6_r900/link_1.stl"/></geometry>
    </collision>
  </link>
  <link name="link_2">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://cellpath_meshes/kr6_r900/link_2.stl"/></geometry>
      <material name="kuka_orange"><color rgba="0.97 0.46 0.0 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://cellpath_meshes/kr6_r900/link_2.stl"/></geometry>
    </collision>
  </link>
  <link name="link_3">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://cellpath_meshes/kr6_r900/link_3.stl"/></geometry>
      <material name="kuka_orange"><color rgba="0.97 0.46 0.0 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://cellpath_meshes/kr6_r900/link_3.stl"/></geometry>
    </collision>
  </link>
  <link name="link_4">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://cellpath_meshes/kr6_r900/link_4.stl"/></geometry>
      <material name="kuka_orange"><color rgba="0.97 0.46 0.0 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://cellpath_meshes/kr6_r900/link_4.stl"/></geometry>
    </collision>
  </link>
  <link name="link_5">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://cellpath_meshes/kr6_r900/link_5.stl"/></geometry>
      <material name="kuka_orange"><color rgba="0.97 0.46 0.0 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://cellpath_meshes/kr6_r900/link_5.stl"/></geometry>
    </collision>
  </link>
  <link name="link_6">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://cellpath_meshes/kr6_r900/link_6.stl"/></geometry>
      <material name="kuka_black"><color rgba="0.1 0.1 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://cellpath_meshes/kr6_r900/link_6.stl"/></geometry>
    </collision>
  </link>
  <link name="tool0">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://cellpath_meshes/kr6_r900/tool0.stl"/></geometry>
      <material name="kuka_black"><color rgba="0.1 0.1 0.1 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://cellpath_meshes/kr6_r900/tool0.stl"/></geometry>
    </collision>
  </link>
  <!-- joint_a1: -170 deg .. 170 deg, 360 deg/s -->
  <joint name="joint_a1" type="revolute">
    <origin xyz="0 0 0.400" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="link_1"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-2.9670597283903604" upper="2.9670597283903604" effort="0" velocity="6.283185307179586"/>
  </joint>
  <!-- joint_a2: -190 deg .. 45 deg, 300 deg/s -->
  <joint name="joint_a2" type="revolute">
    <origin xyz="0.025 0 0" rpy="0 0 0"/>
    <parent link="link_1"/>
    <child link="link_2"/>
    <axis xyz="0 1 0"/>
    <limit lower="-3.3161255787892263" upper="0.7853981633974483" effort="0" velocity="5.235987755982989"/>
  </joint>
  <!-- joint_a3: -120 deg .. 156 deg, 360 deg/s -->
  <joint name="joint_a3" type="revolute">
    <origin xyz="0.455 0 0" rpy="0 0 0"/>
    <parent link="link_2"/>
    <child link="link_3"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0943951023931953" upper="2.722713633111154" effort="0" velocity="6.283185307179586"/>
  </joint>
  <!-- joint_a4: -185 deg .. 185 deg, 381 deg/s -->
  <joint name="joint_a4" type="revolute">
    <origin xyz="0 0 0.035" rpy="0 0 0"/>
    <parent link="link_3"/>
    <child link="link_4"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-3.2288591161895095" upper="3.2288591161895095" effort="0" velocity="6.649704450098396"/>
  </joint>
  <!-- joint_a5: -120 deg .. 120 deg, 388 deg/s -->
  <joint name="joint_a5" type="revolute">
    <origin xyz="0.420 0 0" rpy="0 0 0"/>
    <parent link="link_4"/>
    <child link="link_5"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="0" velocity="6.771877497737998"/>
  </joint>
  <!-- joint_a6: -350 deg .. 350 deg, 615 deg/s -->
  <joint name="joint_a6" type="revolute">
    <origin xyz="0.080 0 0" rpy="0 0 0"/>
    <parent link="link_5"/>
    <child link="link_6"/>
    <axis xyz="-1 0 0"/>
    <limit lower="-6.1086523819801535" upper="6.1086523819801535" effort="0" velocity="10.733774899765127"/>
  </joint>
  <joint name="joint_a6-tool0" type="fixed">
    <origin xyz="0 0 0" rpy="0 1.5707963267948966 0"/>
    <parent link="link_6"/>
    <child link="tool0"/>
  </joint>
</robot>
