name: fuzz
robot:
  urdf: robot/kr6_r900.urdf
  packages: {cellpath_meshes: ../../meshes}
  flange_link: tool0
  placement: {xyz_mm: [0, 0, 10], rpy_deg: [0, 0, 90]}
  joints:
    joint_a1: {acceleration_deg_per_s2: 1400, jerk_deg_per_s3: 14000, position_margin_deg: 2}
tool:
  name: probe
  tcp: {xyz_mm: [0, 0, 200], rpy_deg: [180, 0, 0]}
fixtures:
  - {name: table, box: {size_mm: [1000, 800, 20]}, placement: {xyz_mm: [600, 0, -10]}}
  - {name: post, cylinder: {radius_mm: 50, length_mm: 300}}
  - {name: ball, sphere: {radius_mm: 25}, placement: {xyz_mm: [400, 400, 100], rpy_deg: [0, 0, 0]}}
environment: {octomap: environment/obstacle.bt, placement: {xyz_mm: [0, 0, 0]}}
allowed_collisions: [[base_link, fixture/table], [link_1, fixture/post]]
clearance_mm: 0
validation: {wrist_singularity_deg: 0, position_margin_deg: 1}
motion: {feed_mm_per_s: 50, period_s: 0.002}
toolpaths: [{name: t, file: toolpaths/table2a.csv}]
