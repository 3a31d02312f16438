# yaml-language-server: $schema=../schemas/mission.schema.json
missionlang: 1
name: hover_land
description: >
  The smallest flight: from the ground, fold the arm, take off to 'height', hover for
  'hover_time', fold the arm again and land. The pilot's switch hands the vehicle back
  (manual_control) at any time in the air. It takes off only with the battery above
  'min_battery'. A low battery, an abort, a failed climb or hover and any unhandled failure land
  through emergency_landing, which ends in landed_early (a failure): only the planned landing
  after the hover ends in on_ground (success).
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
  min_battery: {default: 25 %, unit: '%', min: 0 %, max: 100 %, description: Below this charge the vehicle does not take off (and lands if it is flying).}
variables:
  cut_short: false
initial: landed
safe_state: emergency_landing
interrupts:
  - when: not autopilot.sdk_mode
    to: manual_control
    except: [landed, manual_control, on_ground, landed_early, aborted]
    resume: true
    description: The pilot's switch takes the vehicle back in every state off the ground; the flight goes on when the pilot hands back in the air.
  - when: battery.percent < $min_battery
    to: emergency_landing
    except: [landed, emergency_landing, manual_control, on_ground, landed_early, aborted]
    description: A low battery lands the vehicle, and the flight does not count as done.
states:
  landed:
    description: On the ground; wait for the pilot to hand over control and for a charged battery.
    transitions:
      - when: autopilot.sdk_mode and battery.percent >= $min_battery for 1 s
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
        to: emergency_landing
  hovering:
    behavior: hover
    with: {duration: $hover_time}
    transitions:
      - outcome: done
        to: arm_pre_landing_folding
      - outcome: diverged
        to: emergency_landing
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
      - outcome: tipped
        to: aborted
      - outcome: diverged
        to: aborted
  emergency_landing:
    description: The safe state - land where the vehicle is; the flight was cut short.
    enter:
      - set: {cut_short: true}
    behavior: land
    transitions:
      - outcome: done
        to: landed_early
      - outcome: manual
        to: manual_control
      - outcome: not_disarmed
        to: aborted
      - outcome: tipped
        to: aborted
      - outcome: diverged
        to: aborted
  manual_control:
    description: >
      The pilot flies. When the switch returns to SDK in the air the hover goes on, unless the
      flight was already cut short: then the vehicle lands again (emergency_landing).
    transitions:
      - when: autopilot.sdk_mode and pose.z > 0.5 m and not var.cut_short for 1 s
        to: hovering
      - when: autopilot.sdk_mode and pose.z > 0.5 m and var.cut_short for 1 s
        to: emergency_landing
      - when: autopilot.sdk_mode for 1 s
        to: aborted
  on_ground:
    description: Landed after the planned hover.
    final: success
  landed_early:
    description: On the ground after a safety landing (low battery, abort, a failure).
    final: failure
  aborted:
    final: failure
