# yaml-language-server: $schema=../../schemas/mission.schema.json
missionlang: 1
name: launch
description: >
  From the ground into the air, as pick_place and sensor_place both start: fold the arm
  (arm_pre_takeoff_folding), then take off to 'height' (taking_off). Take-off respects the
  pilot's switch: off SDK mode it never spins up ('failed'). Ends 'done' in the air, 'failed'
  when the arm cannot fold or the climb fails.
params:
  height: 1.3 m
  arm_action: fold
initial: arm_pre_takeoff_folding
states:
  arm_pre_takeoff_folding:
    behavior: arm
    with: {action: $arm_action}
    transitions:
      - outcome: done
        to: taking_off
      - outcome: unpowered
        to: failed
      - outcome: unreachable
        to: failed
      - outcome: timed_out
        to: failed
  taking_off:
    behavior: takeoff
    with: {height: $height}
    transitions:
      - outcome: done
        to: airborne
      - outcome: manual
        to: failed
      - outcome: not_armed
        to: failed
      # A climb that diverges ends this fragment in the air, 'failed': the mission that
      # uses it lands from there (pick_place and sensor_place do), so L016 is theirs.
      - outcome: diverged  # missionlang: disable=L016
        to: failed
  airborne:
    final: success
  failed:
    final: failure
