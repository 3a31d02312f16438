# yaml-language-server: $schema=../schemas/mission.schema.json
missionlang: 1
name: waypoint_tour
description: >
  A tour over the table and back: take off, climb with the acceleration-based controller,
  fly two relative waypoints over the table with the MPC, come back to the start on an
  absolute goto with the acceleration controller, hover and land. Every flight failure lands.
rate: 50 Hz
adapter: sim
params:
  cruise_height:
    default: 1.6 m
    unit: m
    min: 1.3 m
    max: 3 m
    description: Height of the tour (the gear clears the table's packages from 1.3 m).
  leg:
    default: 0.6 m
    unit: m
    min: 0.1 m
    max: 1 m
    description: Length of each relative waypoint leg along x.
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
    with: {height: 1.2 m}
    transitions:
      - outcome: done
        to: climbing
      - outcome: manual
        to: manual_control
      - outcome: not_armed
        to: aborted
      - outcome: diverged
        to: landing
  climbing:
    description: Up to the cruise height with the acceleration-based controller.
    behavior: goto
    with: {z: $cruise_height, controller: accel}
    transitions:
      - outcome: reached
        to: touring
      - outcome: diverged
        to: returning
  touring:
    description: Two legs over the table, each relative to the last, flown by the MPC.
    behavior: waypoints
    with:
      relative: true
      controller: mpc
      points:
        - {x: $leg}
        - {x: $leg, z: -0.1 m}
    transitions:
      - outcome: reached
        to: returning
      - outcome: diverged
        to: returning
  returning:
    description: Back over the start, an absolute goto with the acceleration controller.
    behavior: goto
    with: {x: 0 m, z: 1.2 m, controller: accel}
    transitions:
      - outcome: reached
        to: hovering
      - outcome: diverged
        to: landing
  hovering:
    behavior: hover
    with: {duration: 2 s}
    transitions:
      - outcome: done
        to: landing
      - outcome: diverged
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
