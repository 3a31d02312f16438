# yaml-language-server: $schema=../../schemas/mission.schema.json
missionlang: 1
name: touchdown
description: >
  From the air onto the ground, as pick_place and sensor_place both end: fold the arm
  (arm_pre_landing_folding; a fold that fails lands anyway, as the original's does), then land
  and disarm (landing). Ends 'done' on the ground, 'failed' when the landing cannot finish.
initial: arm_pre_landing_folding
states:
  arm_pre_landing_folding:
    behavior: arm
    with: {action: fold}
    transitions:
      - outcome: done
        to: landing
      - outcome: unpowered
        to: landing
      - outcome: unreachable
        to: landing
      - outcome: timed_out
        to: landing
  landing:
    behavior: land
    transitions:
      - outcome: done
        to: on_ground
      - outcome: manual
        to: failed
      - outcome: not_disarmed
        to: failed
      - outcome: tipped
        to: failed
      - outcome: diverged
        to: failed
  on_ground:
    final: success
  failed:
    final: failure
