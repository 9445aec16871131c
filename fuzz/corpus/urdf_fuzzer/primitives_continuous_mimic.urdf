<?xml version="1.0"?>
<robot name="primitives">
  <link name="base"><collision><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><box size="0.2 0.2 0.1"/></geometry></collision></link>
  <link name="l1"><collision><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.3"/></geometry></collision></link>
  <link name="l2"><collision><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><sphere radius="0.04"/></geometry></collision></link>
  <link name="l3"><collision><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><mesh filename="package://p/m.stl" scale="0.001 0.001 0.001"/></geometry></collision></link>
  <link name="l4"><collision><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><box size="0.2 0.2 0.1"/></geometry></collision></link>
  <link name="l5"><collision><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><cylinder radius="0.05" length="0.3"/></geometry></collision></link>
  <link name="l6"><collision><origin xyz="0 0 0.05" rpy="0 0 0"/><geometry><sphere radius="0.04"/></geometry></collision></link>
  <link name="flange"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><origin xyz="0.1 0 0.3" rpy="0 0.1 0"/><axis xyz="0 0 1"/><limit lower="-2.9" upper="2.9" effort="1" velocity="3.5"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/><origin xyz="0.1 0 0.3" rpy="0 0.1 0"/><axis xyz="0 1 0"/><limit lower="-2.9" upper="2.9" effort="1" velocity="3.5"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/><origin xyz="0.1 0 0.3" rpy="0 0.1 0"/><axis xyz="0 -1 0"/><limit lower="-2.9" upper="2.9" effort="1" velocity="3.5"/></joint>
  <joint name="j4" type="revolute"><parent link="l3"/><child link="l4"/><origin xyz="0.1 0 0.3" rpy="0 0.1 0"/><axis xyz="1 0 0"/><limit lower="-2.9" upper="2.9" effort="1" velocity="3.5"/></joint>
  <joint name="j5" type="revolute"><parent link="l4"/><child link="l5"/><origin xyz="0.1 0 0.3" rpy="0 0.1 0"/><axis xyz="0 1 0"/><limit lower="-2.9" upper="2.9" effort="1" velocity="3.5"/></joint>
  <joint name="j6" type="continuous"><parent link="l5"/><child link="l6"/><origin xyz="0.1 0 0.3" rpy="0 0.1 0"/><axis xyz="0 0 -1"/><limit effort="1" velocity="6"/></joint>
  <joint name="j_flange" type="fixed"><parent link="l6"/><child link="flange"/><origin xyz="0 0 0.08" rpy="3.14159 0 0"/></joint>
  <link name="gripper"/>
  <joint name="j_gripper" type="prismatic"><parent link="l6"/><child link="gripper"/><axis xyz="1 0 0"/><limit lower="0" upper="0.04" effort="1" velocity="0.1"/><mimic joint="j6" multiplier="1" offset="0"/></joint>
</robot>
