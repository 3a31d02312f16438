# yaml-language-server: $schema=../schemas/mission.schema.json
missionlang: 1
name: visual_servo
description: >
  Visual servoing to a package marker (the original's visual-servoing state machine, aa §4.3):
  from the ground, fold the arm, take off, pick the closest visible package with
  select_package (never a shelf marker), servo to a pose relative to its marker and hold it
  there for 'hold_time' while the marker is re-measured every camera frame, then fold the arm
  and land. Losing the marker for longer than 'lost_after' while servoing backs off to the
  take-off point and lands; the pilot's switch hands the vehicle back at any time in the air.
  Only a run that held the goal for 'hold_time' ends in on_ground (success): one that found no
  package or lost its marker lands in landed_early, and a flight failure, a low battery or an
  abort lands where the vehicle is (emergency_landing), also in landed_early (a failure).
rate: 50 Hz
adapter: sim
params:
  height:
    default: 1.2 m
    unit: m
    min: 0.5 m
    max: 3 m
    description: Height to take off to.
  goal_x:
    default: -0.6 m
    unit: m
    min: -3 m
    max: 0 m
    description: The vehicle's goal relative to the marker, along x (negative is in front of it).
  goal_z:
    default: 0.35 m
    unit: m
    min: 0 m
    max: 2 m
    description: The vehicle's goal relative to the marker, up.
  hold_time: {default: 3 s, unit: s, min: 0 s, description: How long to hold the goal.}
  lost_after:
    default: 1.5 s
    unit: s
    min: 0.1 s
    description: How long the marker may go unseen before the servoing gives up.
  min_battery: {default: 25 %, unit: '%', min: 0 %, max: 100 %, description: Below this charge the vehicle does not take off (and lands if it is flying).}
variables:
  held: false
  cut_short: false
initial: landed
safe_state: emergency_landing
interrupts:
  - when: not autopilot.sdk_mode
    to: manual_control
    except: [landed, manual_control, on_ground, landed_early, aborted]
    resume: true
    description: The pilot's switch takes the vehicle back in every state off the ground; the flight goes on (returning) when the pilot hands back in the air.
  - when: battery.percent < $min_battery
    to: emergency_landing
    except: [landed, emergency_landing, manual_control, on_ground, landed_early, aborted]
    description: A low battery lands the vehicle, and the run does not count as done.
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
        to: selecting
      - outcome: manual
        to: manual_control
      - outcome: not_armed
        to: aborted
      - outcome: diverged
        to: emergency_landing
  selecting:
    description: The closest visible package not yet on its slot becomes the target.
    behavior: select_package
    with:
      groups:
        - {destination: 21, packages: [11]}
        - {destination: 22, packages: [12]}
        - {destination: 23, packages: [13]}
    transitions:
      - outcome: selected
        to: servoing
      - outcome: none_visible
        to: returning
  servoing:
    description: Fly to the goal relative to the target's marker.
    behavior: visual_servo
    with: {x: $goal_x, z: $goal_z, lost_after: $lost_after}
    transitions:
      - outcome: reached
        to: holding
      - outcome: lost
        to: returning
      - after: 30 s
        to: returning
  holding:
    description: Keep the goal relative to the marker, re-measured every camera frame.
    behavior: visual_servo
    with: {x: $goal_x, z: $goal_z, lost_after: $lost_after, hold: true}
    transitions:
      - after: $hold_time
        to: returning
        do:
          - set: {held: true}
      - outcome: lost
        to: returning
  returning:
    description: Back over the take-off point.
    behavior: goto
    with: {x: 0 m, z: $height}
    transitions:
      - outcome: reached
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
        when: var.held and not var.cut_short
        to: on_ground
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
  emergency_landing:
    description: The safe state - land where the vehicle is; the run was cut short.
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
      The pilot flies. When the switch returns to SDK in the air the vehicle flies back over the
      take-off point (returning) to land, or lands again where it is when the run was already
      cut short.
    transitions:
      - when: autopilot.sdk_mode and pose.z > 0.5 m and not var.cut_short for 1 s
        to: returning
      - when: autopilot.sdk_mode and pose.z > 0.5 m and var.cut_short for 1 s
        to: emergency_landing
      - when: autopilot.sdk_mode for 1 s
        to: aborted
  on_ground:
    description: Landed after holding the goal for 'hold_time'.
    final: success
  landed_early:
    description: On the ground without having held the goal, or after a safety landing.
    final: failure
  aborted:
    final: failure
