<?xml version="1.0"?>
<robot name="lever_arm">
  <link name="base_link"/>
  <link name="link_1"><collision><origin xyz="0 0 0.05"/>
    <geometry><box size="0.1 0.1 0.1"/></geometry></collision></link>
  <link name="link_2"><collision><origin xyz="0 0 0.3"/>
    <geometry><box size="0.06 0.06 0.5"/></geometry></collision></link>
  <link name="link_3"><collision><origin xyz="0.25 0 0"/>
    <geometry><box size="0.4 0.06 0.06"/></geometry></collision></link>
  <link name="link_4"><collision><origin xyz="0.2 0 0"/>
    <geometry><box size="0.1 0.05 0.05"/></geometry></collision></link>
  <link name="link_5"/>
  <link name="link_6"/>
  <link name="tool0"/>
  <link name="lever"><collision><origin xyz="-0.15 0 0"/>
    <geometry><box size="0.3 0.04 0.04"/></geometry></collision></link>
  <joint name="joint_1" type="revolute"><parent link="base_link"/><child link="link_1"/>
    <origin xyz="0 0 0.4"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="0" velocity="2"/></joint>
  <joint name="joint_2" type="revolute"><parent link="link_1"/><child link="link_2"/>
    <origin xyz="0.1 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="0" velocity="2"/></joint>
  <joint name="joint_3" type="revolute"><parent link="link_2"/><child link="link_3"/>
    <origin xyz="0 0 0.6"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="0" velocity="2"/></joint>
  <joint name="joint_4" type="revolute"><parent link="link_3"/><child link="link_4"/>
    <origin xyz="0.5 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-3" upper="3" effort="0" velocity="2"/></joint>
  <joint name="joint_5" type="revolute"><parent link="link_4"/><child link="link_5"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-2" upper="2" effort="0" velocity="2"/></joint>
  <joint name="joint_6" type="revolute"><parent link="link_5"/><child link="link_6"/>
    <origin xyz="0.1 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-3" upper="3" effort="0" velocity="2"/></joint>
  <joint name="tool0_mount" type="fixed"><parent link="link_6"/><child link="tool0"/>
    <origin xyz="0 0 0"/></joint>
  <joint name="lever_joint" type="revolute"><parent link="link_1"/><child link="lever"/>
    <origin xyz="0.1 0.15 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="1.5" effort="0" velocity="2"/>
    <mimic joint="joint_3" multiplier="-1" offset="0.3"/></joint>
  <link name="finger"/>
  <joint name="finger_joint" type="continuous"><parent link="lever"/><child link="finger"/>
    <origin xyz="-0.3 0 0"/><axis xyz="0 0 1"/>
    <mimic joint="lever_joint" multiplier="0.5" offset="-0.1"/></joint>
</robot>
