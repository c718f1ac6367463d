format: manipcat-requirement/1
name: "3T1R Schoenflies parallel manipulator"
description: >-
  A platform that translates in three directions and turns about one fixed direction (the
  pick-and-place motion of a SCARA), carried by four identical legs of four to seven
  one-freedom joints (R and P axes, grouped into U, S or C joints where they meet), each
  driven by one actuator on its joint at the base, within 1.5 m.
dof: 4
dom: 4
motion: 3T1R
qualifier: Schoenflies
architecture: parallel
legs: 4
identical_legs: true
leg_joints: [4, 7]
joint_types: [R, P]
actuators: 4
actuator_placement: base
size: {max: 1.5}
