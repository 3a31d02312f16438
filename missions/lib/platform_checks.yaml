# yaml-language-server: $schema=../../schemas/mission.schema.json
missionlang: 1
name: platform_checks
description: >
  Platform checks reused by missions before take-off: battery charge, arm power and a visible
  marker, each with its own timeout. Finishes 'done' when all pass, 'failed' otherwise.
params:
  min_battery: 50 %
  check_timeout: 10 s
initial: battery
states:
  battery:
    transitions:
      - when: battery.percent >= $min_battery
        to: arm_power
      - after: $check_timeout
        to: failed
  arm_power:
    transitions:
      - when: arm.powered and in_state(arm_power)
        to: camera
      - after: $check_timeout
        to: failed
  camera:
    transitions:
      - when: camera.markers_visible > 0 for 200 ms
        to: passed
      - after: $check_timeout
        to: failed
  passed:
    final: success
  failed:
    final: failure
