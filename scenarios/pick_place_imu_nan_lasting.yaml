# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 2
name: pick_place_imu_nan_lasting
description: >
  The IMU reports NaN from the approach to the first package on: after 2 s of an unhealthy IMU the
  mission-wide health policy lands the vehicle where it is (emergency_touchdown) on the held
  attitude; the run is aborted, never a crash, never a success.
mission: ../missions/pick_place.yaml
adapter: sim
until: 120 s
timeline:
  - {at: {entered: pre_pick, plus: 0.5 s}, fault: imu_nan, for: 200 s}
expect:
  - {state: emergency_touchdown, within: [{entered: pre_pick, plus: 2.5 s}, {entered: pre_pick, plus: 2.6 s}]}
  - {signal: imu.healthy, max: 0, within: [{entered: emergency_touchdown}, 120 s]}
  - {signal: autopilot.armed, max: 0, within: [{exited: emergency_touchdown}, 120 s]}
  - {fault: true, never: true}
  - {final_state: aborted}
  - {final: failure}
