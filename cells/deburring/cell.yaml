# cellpath cell: deburring the rim of a pocketed housing with an angled spindle on a
# Stäubli TX2-60 standing on a riser (see README.md). A robot of another geometry than the
# paper cell's KUKA KR 6 R900 (offset b = 20 mm between axes 1 and 4, candle zero pose,
# A4/A6 over a full turn, rotated joint frames in the URDF), for regression tests.
#
# Units are in the key names (mm, deg, s). Paths are relative to this folder; package://
# URIs resolve through robot.packages. Rotations rpy_deg are URDF roll-pitch-yaw:
# R = Rz(yaw)·Ry(pitch)·Rx(roll).
name: deburring
description: >-
  Staubli TX2-60 on a 400 mm riser turned 30 deg about z, with a spindle whose head is
  angled 30 deg and a 6 mm ball-end deburring cutter (TCP 190 mm from the flange, 45 mm off
  its axis); a 200 x 140 x 60 mm housing with a 120 x 70 x 20 mm pocket on a table.

robot:
  urdf: robot/tx2_60.urdf
  packages:
    cellpath_meshes: ../../meshes
  base_link: base_link
  flange_link: tool0
  # The robot's mounting face on top of the riser, turned 30 deg about the world z axis.
  placement:
    xyz_mm: [0, 0, 400]
    rpy_deg: [0, 0, 30]
  # Limits the URDF lacks. Positions and velocities come from the URDF (Stäubli manual).
  # Accelerations and jerks are estimates, not Stäubli data (the manual does not list them):
  # as for the paper cell, 0.1 s from rest to the nominal speed of each axis (acceleration =
  # velocity / 0.1 s) and jerk ramps of 0.02 s (jerk = acceleration / 0.02 s).
  # Said in every report: these limits are estimates, not the maker's data.
  estimated_limits: "the Staubli manual does not list them: 0.1 s from rest to the nominal speed of each axis (acceleration = velocity / 0.1 s), jerk ramps of 0.02 s (jerk = acceleration / 0.02 s)"
  joints:
    joint_1: {acceleration_deg_per_s2: 4350, jerk_deg_per_s3: 217500}
    joint_2: {acceleration_deg_per_s2: 3850, jerk_deg_per_s3: 192500}
    joint_3: {acceleration_deg_per_s2: 5000, jerk_deg_per_s3: 250000}
    joint_4: {acceleration_deg_per_s2: 9950, jerk_deg_per_s3: 497500}
    joint_5: {acceleration_deg_per_s2: 10650, jerk_deg_per_s3: 532500}
    joint_6: {acceleration_deg_per_s2: 14450, jerk_deg_per_s3: 722500}

tool:
  name: angled_deburring_spindle
  # TCP on the flange (tool0): the cutter tip at (45, 0, 190) mm. The head is angled 30 deg
  # about the flange y axis, so the spindle axis u = Ry(30)·z points from the head to the
  # tip, and the tool axis (tip toward spindle, the TCP's z) is −u: R = Ry(30)·Rx(180).
  tcp:
    xyz_mm: [45, 0, 190]
    rpy_deg: [180, 30, 0]
  # Part meshes are in the flange frame (tool0).
  parts:
    - {name: holder, mesh: package://cellpath_meshes/tx2_60/deburring/deburring_holder.stl, role: holder}
    - {name: cutter, mesh: package://cellpath_meshes/tx2_60/deburring/deburring_cutter.stl, role: cutter}

# The housing (mesh frame: centre of its top face, x along its 200 mm side), top face at
# z 580 mm, turned -15 deg about z. The toolpaths are in this frame (# frame: workpiece).
workpiece:
  name: pocket_housing
  mesh: package://cellpath_meshes/tx2_60/deburring/pocket_housing.stl
  length_unit: m
  placement:
    xyz_mm: [380, -40, 580]
    rpy_deg: [0, 0, -15]

fixtures:
  # The riser under the robot (its top face is the robot's mounting face).
  - name: riser
    box: {size_mm: [260, 260, 400]}
    placement: {xyz_mm: [0, 0, 200], rpy_deg: [0, 0, 30]}
  # The table the housing stands on (its top face is the housing's bottom face, z 520 mm).
  - name: table
    box: {size_mm: [260, 200, 520]}
    placement: {xyz_mm: [380, -40, 260], rpy_deg: [0, 0, -15]}

# The robot's foot stands on the riser.
allowed_collisions:
  - [base_link, fixture/riser]

# Clearance margin between bodies that must not touch.
clearance_mm: 5

validation:
  wrist_singularity_deg: 5
  shoulder_singularity_mm: 50
  elbow_singularity_deg: 5
  min_singular_value: 0.01
  position_margin_deg: 0

# Deburring: 40 mm/s, 0.2 mm cornering tolerance; the toolpaths' directives override these.
motion:
  feed_mm_per_s: 40
  tolerance_mm: 0.2
  angular_tolerance_deg: 0.5
  angular_feed_deg_per_s: 90
  path_acceleration_mm_per_s2: 500
  path_jerk_mm_per_s3: 5000
  angular_acceleration_deg_per_s2: 720
  angular_jerk_deg_per_s3: 7200
  period_s: 0.004

# All in the workpiece frame; written by gen-toolpaths. README.md lists the expected results.
toolpaths:
  - name: rim_chamfer
    file: toolpaths/rim_chamfer.csv
    description: 45 deg chamfer of the pocket rim, two loops, 5-axis corners; validates clean.
  - name: holder_hits_floor
    file: toolpaths/holder_hits_floor.csv
    description: plunge deeper than the cutter's stick-out; collision tool/holder - workpiece at move 4.
  - name: rim_chamfer_gcode
    file: toolpaths/rim_chamfer.nc
    description: rim_chamfer as G-code (G21, G90/G91, F in mm/min, A B C = alpha beta gamma).
  - name: rim_chamfer_apt
    file: toolpaths/rim_chamfer.cls
    description: rim_chamfer as APT CL data (GOTO/x,y,z,i,j,k, FEDRAT/MMPM, RAPID).
