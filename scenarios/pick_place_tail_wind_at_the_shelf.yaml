# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 2
name: pick_place_tail_wind_at_the_shelf
description: >
  A lasting 3 m/s tail wind from the first lift on (seed 2). Leaning into it, the vehicle holds
  its placing pose while the pad, tilted with it, sits 2.6 cm behind its point over the slot;
  place now waits until the pad itself is within 2 cm (pad_tolerance) before it lets go. Before,
  it released there and the red package tipped off the middle board's back edge while the run
  reported done: the scenario's 'final: success' now fails on such a run, because the world's
  ground truth disagrees (a false success), and 'task: done' says so directly.
mission: ../missions/pick_place.yaml
adapter: sim
seed: 2
until: 200 s
timeline:
  - {at: {entered: reaching_post_pick_waypoint, plus: 0.2 s}, fault: wind_gust, with: {x: 3 m/s}, until: 400 s}
expect:
  - {state: place, count: 3}
  - {final_state: done}
  - {final: success}
  - {task: done}
