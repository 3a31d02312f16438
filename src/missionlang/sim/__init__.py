"""The planar pymunk simulation: worlds, vehicle and autopilot model, arm and gripper, contact,
sensors and faults — the platform a mission flies on when no hardware is attached.

Submodules import their heavy dependencies (pymunk, numpy, cv2) themselves, so importing this
package is cheap; nothing here may import the interpreter, runner or CLI.
"""
