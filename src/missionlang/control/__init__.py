"""Controllers and reference trajectories of the paper's control layer (sections III-A to III-C).

Plain, typed, time-explicit functions and classes with units in their names, usable without a
mission: the acceleration-based controller, degree-9 rest-to-rest references, the poking grasp
trajectory, 2-DoF arm kinematics, visual-servoing math and the MPC. Imports numpy (and casadi in
the MPC only); must not import the interpreter, runner, adapters or CLI.
"""
