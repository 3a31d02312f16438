# yaml-language-server: $schema=../../schemas/world.schema.json
# The paper's remote sensor placement (section VII): the vehicle carries an adhesive sensor
# payload to a region of interest on a wall, presses it on and checks that it holds.
world: 1
name: wall_sensor
description: A wall with a region of interest; the vehicle starts landed, holding an adhesive sensor payload.

vehicle:
  mass: 3.2 kg
  inertia: 0.09 kg*m^2
  arm:
    link_lengths: [30 cm, 25 cm]
    link_masses: [45 g, 35 g]
  gripper:
    tolerance: 2 cm
    # The sensor's plate may turn on the pad against 0.1 N*m (mine): held rigid, the vehicle's
    # lean turning round from the press to the check's pull (about 12 deg) peeled the
    # adhesive off the wall (3 of 101 campaign trials).
    hold_moment: 0.1 N*m

start: {x: 0 m, z: 0 m, pitch: 0 deg}       # landed, 2.5 m from the wall, the sensor held out

wall:
  x: {uniform: [2.4 m, 2.6 m]}
  roi:
    z_min: 1.3 m
    z_max: 1.7 m
  payload:
    mass: 90 g                                  # a small camera with an adhesive pad
    force_threshold: {uniform: [3 N, 5 N]}      # press at least this hard ...
    dwell_time: 500 ms                          # ... for at least this long
    hold_force: 15 N
    failure_probability: 0.05

wind:
  x: {normal: {mean: 0 m/s, std: 0.2 m/s, min: -0.6 m/s, max: 0.6 m/s}}
  gust_std: 0.1 m/s
