# yaml-language-server: $schema=../../schemas/world.schema.json
# The paper's pick-and-place set-up (section VI): packages of 120-170 g with AR markers and
# magnetic mating plates on a table, sorted into marked slots of a three-board shelf (the top board
# set back, so that in the planar world no slot's label hides another's from the vehicle).
world: 1
name: table_shelf
description: Packages on a table, each with a marker and a mating plate, and a shelf with marked destination slots.

vehicle:
  mass: 3.2 kg                 # modified DJI Matrice with camera, NUC and arm
  inertia: 0.09 kg*m^2         # about the pitch axis
  arm:
    link_lengths: [30 cm, 25 cm]
    link_masses: [45 g, 35 g]
    mount: {x: 0 cm, z: -10 cm}
  gripper:
    tolerance: 2 cm            # configurable up to the paper's 3 cm

start: {x: 0 m, z: 0 m, pitch: 0 deg, pad_marker_id: 30}   # landed on its home pad

table:
  x: 1.2 m
  height: 75 cm
  length: 1.2 m

packages:
  - name: red
    marker_id: 11
    mass: {uniform: [120 g, 170 g]}
    x: {uniform: [0.8 m, 0.9 m]}
    length: 12 cm
    height: 8 cm
    destination: 21
    mating_plate: {width: 6 cm}
  - name: green
    marker_id: 12
    mass: 150 g
    x: {normal: {mean: 1.15 m, std: 2 cm, min: 1.05 m, max: 1.25 m}}
    length: 10 cm
    height: 8 cm
    destination: 22
    mating_plate: {width: 6 cm}
  - name: blue
    marker_id: 13
    mass: {choice: [120 g, 145 g, 170 g]}
    x: 1.5 m
    length: 10 cm
    height: 6 cm
    destination: 23
    mating_plate: {width: 5 cm}

shelf:
  slots:
    - {marker_id: 23, x: 3.0 m, z: 0.5 m, width: 20 cm}    # bottom board
    - {marker_id: 21, x: 3.0 m, z: 1.1 m, width: 20 cm}    # middle board
    - {marker_id: 22, x: 3.4 m, z: 1.6 m, width: 20 cm}    # top board, set back

wind:
  x: {uniform: [-0.3 m/s, 0.3 m/s]}
  z: 0 m/s
  gust_std: 0.1 m/s

faults:
  attach_failure_probability: 0.1    # the paper: about 80 % of picks succeed without recovery
  marker_loss_probability: 0.02
  frame_drop_probability: 0.01
