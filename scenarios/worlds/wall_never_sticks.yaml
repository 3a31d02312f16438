# yaml-language-server: $schema=../../schemas/world.schema.json
# A scenario fixture: the wall of missions/worlds/wall_sensor.yaml with an adhesive that never
# sticks, so every press of the sensor fails its adhesion check.
world: 1
name: wall_never_sticks
description: A wall with a region of interest; the vehicle starts landed, holding an adhesive sensor payload.

vehicle:
  mass: 3.2 kg
  inertia: 0.09 kg*m^2
  arm:
    link_lengths: [30 cm, 25 cm]
    link_masses: [45 g, 35 g]
  gripper:
    tolerance: 2 cm

start: {x: 0 m, z: 0 m, pitch: 0 deg}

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
    failure_probability: 1            # the adhesive never sticks

wind:
  x: {normal: {mean: 0 m/s, std: 0.2 m/s, min: -0.6 m/s, max: 0.6 m/s}}
  gust_std: 0.1 m/s
