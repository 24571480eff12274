"""The 3-DOF manipulator of chapter 4 (Yan 2017, ch. 3): parameters, kinematics, Newton–Euler
dynamics, Drake and Pinocchio models, observers and the computed-torque loop (also the joint of
chapter 7)."""
