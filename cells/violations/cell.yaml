# cellpath cell: one toolpath per violation the validator reports (see README.md).
name: violations
description: >-
  KUKA KR 6 R900 sixx with the paper cell's spindle (holder + 10 mm ball-nose cutter, TCP
  200 mm from the flange), a 160 x 120 x 80 mm block on a table, a 1 mm plate, a tall block,
  and a scanned pillar (OctoMap).

robot:
  urdf: ../paper/robot/kr6_r900.urdf
  packages:
    cellpath_meshes: ../../meshes
  base_link: base_link
  flange_link: tool0
  placement:
    xyz_mm: [0, 0, 0]
    rpy_deg: [0, 0, 0]
  # Said in every report: these limits are estimates, not the maker's data.
  estimated_limits: "as the paper cell: 0.1 s from rest to the rated speed of each axis, jerk ramps of 0.02 s"
  joints:
    # A1 warns 10 deg before its +-170 deg limits (the position_limit case).
    joint_a1: {acceleration_deg_per_s2: 3600, jerk_deg_per_s3: 180000, position_margin_deg: 10}
    joint_a2: {acceleration_deg_per_s2: 3000, jerk_deg_per_s3: 150000}
    joint_a3: {acceleration_deg_per_s2: 3600, jerk_deg_per_s3: 180000}
    joint_a4: {acceleration_deg_per_s2: 3810, jerk_deg_per_s3: 190500}
    joint_a5: {acceleration_deg_per_s2: 3880, jerk_deg_per_s3: 194000}
    joint_a6: {acceleration_deg_per_s2: 6150, jerk_deg_per_s3: 307500}

tool:
  name: spindle_d10_ball_nose
  tcp:
    xyz_mm: [0, 0, 200]
    rpy_deg: [180, 0, 0]
  parts:
    - {name: holder, mesh: package://cellpath_meshes/tools/spindle_holder.stl, role: holder}
    - {name: cutter, mesh: package://cellpath_meshes/tools/spindle_cutter.stl, role: cutter}

workpiece:
  name: block
  mesh: package://cellpath_meshes/violations/block_workpiece.stl
  length_unit: m
  placement:
    xyz_mm: [550, 0, 250]
    rpy_deg: [0, 0, 0]

fixtures:
  # A tall block (column) beside the robot, 550 mm from axis 1 at 60 deg: the forearm of the
  # link_hits_fixture move sweeps into it while the tool stays outside it.
  - name: tall_block
    box: {size_mm: [100, 100, 680]}
    placement: {xyz_mm: [275, 476.314, 340], rpy_deg: [0, 0, 60]}
  - name: table
    box: {size_mm: [300, 300, 170]}
    placement: {xyz_mm: [550, 0, 85]}
  # A 1 mm sheet across the thin_plate move (its normal along that move, 550 mm from axis 1,
  # top edge at z 450.5 mm), centred between two 4 ms samples of the move.
  - name: thin_plate
    box: {size_mm: [1, 100, 200]}
    placement: {xyz_mm: [388.319, -389.499, 350.5], rpy_deg: [0, 0, 45]}

environment:
  octomap: environment/obstacle.bt
  placement: {xyz_mm: [-388.909, 388.909, 0], rpy_deg: [0, 0, 45]}

allowed_collisions: []

clearance_mm: 5

validation:
  wrist_singularity_deg: 5
  shoulder_singularity_mm: 50
  elbow_singularity_deg: 5
  min_singular_value: 0.01
  position_margin_deg: 0
  # The cell pairs' minimum clearance measured exactly within 10 mm (clean_tight_clearance
  # passes 6 mm from the table, beyond the 5 mm margin).
  clearance_horizon_mm: 10

motion:
  feed_mm_per_s: 100
  tolerance_mm: 0.5
  angular_tolerance_deg: 0.5
  angular_feed_deg_per_s: 120
  path_acceleration_mm_per_s2: 15000
  path_jerk_mm_per_s3: 500000
  angular_acceleration_deg_per_s2: 1440
  angular_jerk_deg_per_s3: 14400
  period_s: 0.004

# One toolpath per event kind; expected/<name>.json holds each verdict (README.md).
toolpaths:
  - {name: self_collision, file: toolpaths/self_collision.csv, description: holder folds into link_2}
  - {name: holder_hits_workpiece, file: toolpaths/holder_hits_workpiece.csv, description: cutter cuts then the holder enters the block}
  - {name: link_hits_fixture, file: toolpaths/link_hits_fixture.csv, description: forearm sweeps into the tall block}
  - {name: link_hits_octomap, file: toolpaths/link_hits_octomap.csv, description: forearm sweeps into the scanned pillar}
  - {name: thin_plate, file: toolpaths/thin_plate.csv, description: fast move cuts a 1 mm plate between two samples}
  - {name: position_limit, file: toolpaths/position_limit.csv, description: A1 inside its 10 deg margin}
  - {name: velocity_limit, file: toolpaths/velocity_limit.csv, description: A1 faster than 360 deg/s (the paper's plan as programmed)}
  - {name: feed_held, file: toolpaths/feed_held.csv, description: the same move planned by default - the feed schedule holds A1 at its limit}
  - {name: wrist_singularity, file: toolpaths/wrist_singularity.csv, description: A5 within 5 deg of zero}
  - {name: unreachable, file: toolpaths/unreachable.csv, description: a pose needing A5 beyond 120 deg}
  - {name: configuration_change, file: toolpaths/configuration_change.csv, description: tool spin forces a wrist flip (joint jump)}
  - {name: clean_tight_clearance, file: toolpaths/clean_tight_clearance.csv, description: legal pass 6 mm from the table}
