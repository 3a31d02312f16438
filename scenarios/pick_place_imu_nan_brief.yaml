# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 2
name: pick_place_imu_nan_brief
description: >
  The IMU reports NaN for 1 s while the vehicle backs off the shelf after the first placing:
  the health monitor marks it unhealthy and holds its last good attitude, the behaviors fly
  on, and the mission places every package. Before, the NaN made the flight behavior fault,
  the safe state's behaviors faulted too, and the vehicle crashed into the shelf (found by
  the fault matrix).
mission: ../missions/pick_place.yaml
adapter: sim
until: 200 s
timeline:
  - {at: {entered: reaching_post_place_waypoint, plus: 0.2 s}, fault: imu_nan, for: 1 s}
expect:
  - {signal: imu.healthy, max: 0, within: [{entered: reaching_post_place_waypoint, plus: 0.25 s}, {entered: reaching_post_place_waypoint, plus: 1.15 s}]}
  - {signal: imu.healthy, min: 1, within: [{entered: reaching_post_place_waypoint, plus: 1.3 s}, 200 s]}
  - {fault: true, never: true}
  - {state: emergency_touchdown, never: true}
  - {final_state: done}
