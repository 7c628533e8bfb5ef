"""The robot and its dynamics: the robot argument (URDF, example-robot-data, built-in rods),
batched G, I, C from Pinocchio, the coefficients' names and exact trigonometric expansions,
joint friction, identification records and the seeded states every measured error uses.

Everything above this folder (reductions, forms, files, reports) reads the robot through it;
it reads nothing above it.
"""
