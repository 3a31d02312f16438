"""``kinematic``: a fast, deterministic, analytic double of the ``sim`` adapter.

No physics engine: the vehicle is a point mass with an attitude (:mod:`.vehicle`), flown
either by the sim's commands (``rpyt`` through the sim autopilot's 20 ms delay and
second-order attitude response, ``motors``) or by the test double's own setpoint modes
(``position_setpoint``, ``velocity_setpoint``, ``yaw_setpoint``: bounded speed and
acceleration, settling exactly). The arm's joints integrate ``arm_joint_velocity`` (or
``arm_cartesian`` through the sim's Cartesian arm controller, or ``arm_joints`` targets)
inside the sim's limits; ``arm_power`` stops them. With a sim world (``world: 1``) the scene
(:mod:`.scene`) holds the world's table, shelf boards, wall and packages as boxes: the
gripper's pad and what it holds push on them as stiff springs, the magnet attaches a package
(or the sensor payload) on landing within the world's tolerance, the adhesive sticks the
payload to the wall after a press held for its dwell, and :meth:`KinematicAdapter.
placed_packages` says which packages rest on their slots. The nose camera and the depth
sensor (:mod:`.perception`) are the sim's analytic ones, fed with this model's poses. The
thrust-gain estimate is the loaded vehicle's true gain (held while frozen); the contact-force
estimate is the contact and drag force, filtered as the sim's estimator filters.

Without a world file, or with a kinematic world (:mod:`.config`), the vehicle starts on the
ground at the origin (or the world's start) with the arm straight down, the gripper's switch
follows ``gripper: engage | release``, ``camera.markers_visible`` is the configured count and
no detections or depth points are published, as before.

Integration uses fixed sub-steps (at most 5 ms in the rpyt model, 10 ms in the setpoint modes)
that depend only on the times asked for; the world's random draws (attach and adhesion
failures, camera drop-outs and marker noise) come from the seed as in the sim: the same
commands and seed give bit-identical observations. Scenario faults are not supported
(``fault_kinds`` is empty: a fault is refused with the sim's list); tests override any signal
from a time on with :meth:`KinematicAdapter.inject`. numpy is imported when the adapter is
built (the arm controller; the camera and depth sensor with a sim world), never inside a tick.
Imports the adapter interface, signals, units, the loader, the world reader, the control
layer's arm and attitude models and the sim's camera and depth geometry; never pymunk, the
interpreter, the runner or the CLI.
"""

from __future__ import annotations

from missionlang.adapters.kinematic.adapter import COMMANDS, KinematicAdapter
from missionlang.adapters.kinematic.config import KinematicConfig, load_world

__all__ = ["COMMANDS", "KinematicAdapter", "KinematicConfig", "load_world"]
