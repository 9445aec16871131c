<?xml version="1.0"?>
<!-- Stäubli TX2-60 (floor mount, standard arm), written by hand for cellpath.

     Source of every number: Stäubli, "TX2 series 60 family, Instruction manual",
     D28082802D, 01/12/2016 (dimensions, amplitude and nominal speed of each axis), as
     transcribed by ROS-Industrial (staubli_experimental/staubli_tx2_60_support, whose
     package.xml cites that manual). Cross-check with the TX2-60 data sheet: reach between
     axis 1 and the flange 670 mm = 290 + 310 + 70 mm.

       axis 2 above the mounting face        375 mm   (OPW c1; axis 2 intersects axis 1)
       axis 2 to axis 3 (upper arm)          290 mm   (OPW c2; a1 = 0: no shoulder offset)
       axis 3 to axis 5 (forearm)            310 mm   (OPW c3; a2 = 0: no elbow offset)
       axis 5 to the flange face              70 mm   (OPW c4)
       offset of axis 4 from axis 1           20 mm   (OPW b, along axis 2, toward +y here)

     Zero pose: the "candle", upper arm and forearm vertical, flange face up at
     (0, 20, 1045) mm in base_link. Positive joint senses (the manual's): A1 about +z (up),
     A2 and A3 about +y (they tilt the arm toward +x), A4 and A6 about +z along the arm,
     A5 about +y (tilts the flange toward +x).

     Deliberately written unlike cells/paper/robot/kr6_r900.urdf, to show that cellpath
     derives the kinematics from the URDF and not from one vendor's conventions: link frames
     are rotated against each other (joint origins with rpy), axes are given as +z, +x or -z
     of those frames (-z where the frame is flipped, joint_3 and joint_5), joint_4 and
     joint_5 are not at the joint axes' intersection point of the DH convention (any point
     on the axis is the same joint), tool0 sits 20 mm beyond the frame of joint 6 and is
     turned 180 deg about z against it. tool0 follows the ROS-Industrial convention: at
     q = 0 it is aligned with base_link (z out of the flange = up, x forward). tool0 has no
     geometry (the tool's parts carry their own adapter).

     Joint frames in base_link at q = 0 (x, y, z axes of each child link):
       link_1  origin (0, 0, 375)     axes  +X  +Y  +Z
       link_2  origin (0, 0, 375)     axes  +Z  +X  +Y   (x along the upper arm)
       link_3  origin (0, 20, 665)    axes  +Z  -X  -Y   (x along the forearm)
       link_4  origin (0, 20, 785)    axes  +Z  -X  -Y
       link_5  origin (0, 20, 975)    axes  +Z  -X  -Y   (wrist centre)
       link_6  origin (0, 20, 1025)   axes  -X  -Y  +Z
       tool0   origin (0, 20, 1045)   axes  +X  +Y  +Z

     Units: metres, radians, radians per second. Effort is not modelled (0). Meshes:
     scripts/gen-meshes (metres, in each link frame), collision = visual. -->
<robot name="staubli_tx2_60">
  <material name="staubli_yellow"><color rgba="1.0 0.63 0.0 1"/></material>
  <material name="staubli_grey"><color rgba="0.74 0.76 0.78 1"/></material>
  <link name="base_link">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://cellpath_meshes/tx2_60/base_link.stl"/></geometry>
      <material name="staubli_yellow"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://cellpath_meshes/tx2_60/base_link.stl"/></geometry>
    </collision>
  </link>
  <link name="link_1">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://cellpath_meshes/tx2_60/link_1.stl"/></geometry>
      <material name="staubli_yellow"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://cellpath_meshes/tx2_60/link_1.stl"/></geometry>
    </collision>
  </link>
  <link name="link_2">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://cellpath_meshes/tx2_60/link_2.stl"/></geometry>
      <material name="staubli_yellow"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://cellpath_meshes/tx2_60/link_2.stl"/></geometry>
    </collision>
  </link>
  <link name="link_3">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://cellpath_meshes/tx2_60/link_3.stl"/></geometry>
      <material name="staubli_yellow"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://cellpath_meshes/tx2_60/link_3.stl"/></geometry>
    </collision>
  </link>
  <link name="link_4">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://cellpath_meshes/tx2_60/link_4.stl"/></geometry>
      <material name="staubli_yellow"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://cellpath_meshes/tx2_60/link_4.stl"/></geometry>
    </collision>
  </link>
  <link name="link_5">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://cellpath_meshes/tx2_60/link_5.stl"/></geometry>
      <material name="staubli_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://cellpath_meshes/tx2_60/link_5.stl"/></geometry>
    </collision>
  </link>
  <link name="link_6">
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://cellpath_meshes/tx2_60/link_6.stl"/></geometry>
      <material name="staubli_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="package://cellpath_meshes/tx2_60/link_6.stl"/></geometry>
    </collision>
  </link>
  <link name="tool0"/>

  <!-- joint_1: axis 1, 375 mm above the mounting face; -180 deg .. 180 deg, 435 deg/s -->
  <joint name="joint_1" type="revolute">
    <origin xyz="0 0 0.375" rpy="0 0 0"/>
    <parent link="base_link"/>
    <child link="link_1"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="0" velocity="7.592182246175334"/>
  </joint>
  <!-- joint_2: axis 2 through axis 1 (a1 = 0); -127.5 deg .. 127.5 deg, 385 deg/s.
       link_2 turned so that its x runs up the upper arm and its z is base +y. -->
  <joint name="joint_2" type="revolute">
    <origin xyz="0 0 0" rpy="-1.5707963267948966 -1.5707963267948966 0"/>
    <parent link="link_1"/>
    <child link="link_2"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.2252947962927703" upper="2.2252947962927703" effort="0" velocity="6.719517620178169"/>
  </joint>
  <!-- joint_3: 290 mm up the upper arm, 20 mm along axis 2 (the offset b);
       -152.5 deg .. 152.5 deg, 500 deg/s. link_3 flipped about its x (z = base -y), so the
       axis is -z. -->
  <joint name="joint_3" type="revolute">
    <origin xyz="0.290 0 0.020" rpy="3.141592653589793 0 0"/>
    <parent link="link_2"/>
    <child link="link_3"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-2.6616271092913526" upper="2.6616271092913526" effort="0" velocity="8.726646259971648"/>
  </joint>
  <!-- joint_4: the forearm's roll axis (link_3's x), frame placed 120 mm up the forearm
       where the rotating forearm begins; -270 deg .. 270 deg, 995 deg/s. -->
  <joint name="joint_4" type="revolute">
    <origin xyz="0.120 0 0" rpy="0 0 0"/>
    <parent link="link_3"/>
    <child link="link_4"/>
    <axis xyz="1 0 0"/>
    <limit lower="-4.71238898038469" upper="4.71238898038469" effort="0" velocity="17.36602605734358"/>
  </joint>
  <!-- joint_5: the wrist centre, 310 mm from axis 3 (190 mm beyond joint_4's frame); axis
       base +y = link_4's -z; -121 deg .. 132.5 deg, 1065 deg/s. -->
  <joint name="joint_5" type="revolute">
    <origin xyz="0.190 0 0" rpy="0 0 0"/>
    <parent link="link_4"/>
    <child link="link_5"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-2.111848394913139" upper="2.3125612588924866" effort="0" velocity="18.58775653373961"/>
  </joint>
  <!-- joint_6: 50 mm from the wrist centre (the A6 bearing), link_6's z along the flange
       normal; -270 deg .. 270 deg, 1445 deg/s. -->
  <joint name="joint_6" type="revolute">
    <origin xyz="0.050 0 0" rpy="1.5707963267948966 0 1.5707963267948966"/>
    <parent link="link_5"/>
    <child link="link_6"/>
    <axis xyz="0 0 1"/>
    <limit lower="-4.71238898038469" upper="4.71238898038469" effort="0" velocity="25.220007691318063"/>
  </joint>
  <!-- tool0: the flange face (ISO 9409-1), 70 mm from the wrist centre, z out of the flange,
       turned 180 deg about z against link_6. -->
  <joint name="joint_6-tool0" type="fixed">
    <origin xyz="0 0 0.020" rpy="0 0 3.141592653589793"/>
    <parent link="link_6"/>
    <child link="tool0"/>
  </joint>
</robot>
