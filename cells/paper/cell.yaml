# cellpath cell: the examples of "Kinematic Tool-Path Smoothing for 6-Axis Industrial
# Machining Robots" (Tables 1-3) on a KUKA KR 6 R900 sixx with a straight spindle.
#
# Units are in the key names (mm, deg, s). Paths are relative to this folder; package://
# URIs resolve through robot.packages. Rotations rpy_deg are URDF roll-pitch-yaw:
# R = Rz(yaw)·Ry(pitch)·Rx(roll).
name: paper
description: >-
  KUKA KR 6 R900 sixx with an 80 mm spindle and a 10 mm ball-nose cutter (TCP 200 mm from
  the flange at the cutter tip); the paper's tool poses are in the robot base frame.

robot:
  urdf: robot/kr6_r900.urdf
  packages:
    cellpath_meshes: ../../meshes
  base_link: base_link
  flange_link: tool0
  # Pose of the robot base in the world.
  placement:
    xyz_mm: [0, 0, 0]
    rpy_deg: [0, 0, 0]
  # Limits the URDF lacks. Velocities and positions come from the URDF (KUKA data sheet).
  # Accelerations and jerks are estimates, not KUKA data (KUKA does not publish them): about
  # 0.1 s from rest to the rated speed of each axis (acceleration = velocity / 0.1 s) and jerk
  # ramps of 0.02 s (jerk = acceleration / 0.02 s), in line with what a KR AGILUS reaches. The
  # paper's Table 3 at 80 mm/s and 0.5 mm peaks at 642, 270, 750, 2694, 1731, 1167 deg/s² on
  # A1-A6, inside these.
  # Said in every report: these limits are estimates, not the maker's data.
  estimated_limits: "KUKA does not publish them: 0.1 s from rest to the rated speed of each axis (acceleration = velocity / 0.1 s), jerk ramps of 0.02 s (jerk = acceleration / 0.02 s)"
  joints:
    joint_a1: {acceleration_deg_per_s2: 3600, jerk_deg_per_s3: 180000}
    joint_a2: {acceleration_deg_per_s2: 3000, jerk_deg_per_s3: 150000}
    joint_a3: {acceleration_deg_per_s2: 3600, jerk_deg_per_s3: 180000}
    joint_a4: {acceleration_deg_per_s2: 3810, jerk_deg_per_s3: 190500}
    joint_a5: {acceleration_deg_per_s2: 3880, jerk_deg_per_s3: 194000}
    joint_a6: {acceleration_deg_per_s2: 6150, jerk_deg_per_s3: 307500}

tool:
  name: spindle_d10_ball_nose
  # TCP on the flange (tool0): the cutter tip, 200 mm out along the flange z axis; its z axis
  # is the tool axis, tip toward spindle, i.e. opposite to the flange z axis: Rx(180 deg).
  tcp:
    xyz_mm: [0, 0, 200]
    rpy_deg: [180, 0, 0]
  # Part meshes are in the flange frame (tool0).
  parts:
    - {name: holder, mesh: package://cellpath_meshes/tools/spindle_holder.stl, role: holder}
    - {name: cutter, mesh: package://cellpath_meshes/tools/spindle_cutter.stl, role: cutter}

# The stock: a 120 x 80 x 40 mm aluminium blank (mesh frame: centre of its top face). Its top
# face lies at z 695 mm under the footprint of the paper's paths (x 550-604, y 10-42 mm, tool
# tip at z 700-710 mm), so the tip stays at least 5 mm above it: the paper's paths are air cuts
# a few millimetres above the stock.
workpiece:
  name: aluminium_blank
  mesh: package://cellpath_meshes/workpieces/paper_blank.stl
  length_unit: m
  placement:
    xyz_mm: [577, 26, 695]
    rpy_deg: [0, 0, 0]

# The vise holding the blank, on a riser standing on the floor (mesh frame: centre of the
# clamping face, which is the blank's bottom face at z 655 mm).
fixtures:
  - name: vise
    mesh: package://cellpath_meshes/fixtures/paper_vise.stl
    length_unit: m
    placement:
      xyz_mm: [577, 26, 655]
      rpy_deg: [0, 0, 0]

# Body pairs that may touch besides adjacent links (names: link names, tool/<part>,
# workpiece, fixture/<name>, environment). None are needed here.
allowed_collisions: []

# Clearance margin between bodies that must not touch.
clearance_mm: 5

# Validation thresholds (these are the defaults).
validation:
  wrist_singularity_deg: 5
  shoulder_singularity_mm: 50
  elbow_singularity_deg: 5
  min_singular_value: 0.01
  position_margin_deg: 0

# Planner defaults; a toolpath's directives (feed, tolerances) and the request override them.
motion:
  feed_mm_per_s: 100
  tolerance_mm: 0.5
  angular_tolerance_deg: 0.5
  angular_feed_deg_per_s: 120
  path_acceleration_mm_per_s2: 1000
  path_jerk_mm_per_s3: 10000
  angular_acceleration_deg_per_s2: 1440
  angular_jerk_deg_per_s3: 14400
  period_s: 0.004

toolpaths:
  - name: table1
    file: toolpaths/table1.csv
    description: Table 1, point-to-point move (Sec. 2.3, Fig. 3); 100 mm/s, 2 mm.
  - name: table2a
    file: toolpaths/table2a.csv
    description: Table 2(a), acute-angled corner (Sec. 3.4, Fig. 7); 100 mm/s, 2 mm.
  - name: table2b
    file: toolpaths/table2b.csv
    description: Table 2(b), obtuse-angled corner (Sec. 3.4, Fig. 7); 100 mm/s, 2 mm.
  - name: table3
    file: toolpaths/table3.csv
    description: Table 3, multi-segmented tool-path with six corners (Sec. 4, Figs. 8-10); 80 mm/s, 0.5 mm.
