format: manipcat-requirement/1
name: "0T3R spherical parallel manipulator"
description: >-
  A platform that turns in three directions about one fixed point and never translates:
  three identical legs of three revolute joints, each driven by one actuator at the base.
  Gosselin's spherical 3-RRR and the Agile Eye meet it.
dof: 3
dom: 3
motion: 0T3R
qualifier: spherical
architecture: parallel
legs: 3
identical_legs: true
leg_joints: [3, 3]
joint_types: [R]
actuators: 3
actuator_placement: base
