# yaml-language-server: $schema=../schemas/mission.schema.json
missionlang: 1
name: hover_land
description: >
  The smallest flight: from the ground, fold the arm, take off to 'height', hover for
  'hover_time', fold the arm again and land. The pilot's switch hands the vehicle back
  (manual_control) at any time in the air; a failed climb or hover lands.
rate: 50 Hz
adapter: sim
params:
  height:
    default: 1.2 m
    unit: m
    min: 0.5 m
    max: 3 m
    description: Height to take off to.
  hover_time: {default: 3 s, unit: s, min: 0 s, description: How long to hover before landing.}
initial: landed
safe_state: landing
interrupts:
  - when: not autopilot.sdk_mode
    to: manual_control
    except: [landed, manual_control, on_ground, aborted]
    description: The pilot's switch takes the vehicle back in every state off the ground.
  - when: battery.percent < 25 %
    to: landing
    except: [landed, landing, manual_control, on_ground, aborted]
    description: A low battery lands the vehicle.
states:
  landed:
    description: On the ground; wait for the pilot to hand over control.
    transitions:
      - when: autopilot.sdk_mode for 1 s
        to: arm_pre_takeoff_folding
      - after: 60 s
        to: aborted
  arm_pre_takeoff_folding:
    behavior: arm
    with: {action: fold}
    transitions:
      - outcome: done
        to: taking_off
      - outcome: unpowered
        to: aborted
      - outcome: unreachable
        to: aborted
      - outcome: timed_out
        to: aborted
  taking_off:
    behavior: takeoff
    with: {height: $height}
    transitions:
      - outcome: done
        to: hovering
      - outcome: manual
        to: manual_control
      - outcome: not_armed
        to: aborted
      - outcome: diverged
        to: landing
  hovering:
    behavior: hover
    with: {duration: $hover_time}
    transitions:
      - outcome: done
        to: arm_pre_landing_folding
      - outcome: diverged
        to: landing
  arm_pre_landing_folding:
    behavior: arm
    with: {action: fold}
    transitions:
      - outcome: done
        to: landing
      - outcome: unpowered
        to: landing
        description: Land anyway, as the original's ArmPreLandingFolding does.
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
        to: manual_control
      - outcome: not_disarmed
        to: aborted
      - outcome: diverged
        to: aborted
  manual_control:
    description: The pilot flies; back to hovering when the switch returns to SDK in the air.
    transitions:
      - when: autopilot.sdk_mode and pose.z > 0.5 m for 1 s
        to: hovering
      - when: autopilot.sdk_mode for 1 s
        to: aborted
  on_ground:
    final: success
  aborted:
    final: failure
