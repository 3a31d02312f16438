# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 2
name: sensor_place_imu_nan_lasting
description: >
  The IMU reports NaN from the press on: after 2 s of an unhealthy IMU the mission-wide
  health policy ends the placing in the safe state, which lets go of the sensor at the wall,
  backs away, flies home on the held attitude and lands; the run is a failure, never a crash.
mission: ../missions/sensor_place.yaml
adapter: sim
until: 120 s
timeline:
  - {at: {entered: place, plus: 0.5 s}, fault: imu_nan, for: 200 s}
expect:
  - {state: emergency_exit, within: [{entered: place, plus: 2.5 s}, {entered: place, plus: 2.6 s}]}
  - {sequence: [place, emergency_exit.letting_go, emergency_exit.backing_away, emergency_exit.flying_home, emergency_exit.landing]}
  - {signal: autopilot.armed, max: 0, within: [{entered: emergency_exit.on_ground}, 120 s]}
  - {fault: true, never: true}
  - {final_state: aborted}
  - {final: failure}
