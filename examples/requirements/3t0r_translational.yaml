format: manipcat-requirement/1
name: "3T0R translational parallel manipulator"
description: >-
  A platform that translates in three directions and never turns: three identical legs of
  four or five one-freedom joints (R and P axes, grouped into U, S or C joints where they
  meet), each leg driven by one actuator on its joint at the base. The 3-PRRR of Wang &
  Baron's Fig. 3b and the Tripteron meet it.
dof: 3
dom: 3
motion: 3T0R
qualifier: translational
architecture: parallel
legs: 3
identical_legs: true
leg_joints: [4, 5]
joint_types: [R, P]
actuators: 3
actuator_placement: base
parasitic_motion_allowed: false
