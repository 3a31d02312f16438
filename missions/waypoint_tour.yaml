# yaml-language-server: $schema=../schemas/mission.schema.json
missionlang: 1
name: waypoint_tour
description: >
  A tour over the table and back: take off, climb with the acceleration-based controller,
  fly two relative waypoints over the table with the MPC, come back to the start on an
  absolute goto with the acceleration controller, hover and land. A leg that diverges flies
  back and lands, and any other flight failure, a low battery or an abort lands where the
  vehicle is (emergency_landing): each of those ends in landed_early (a failure), so only a
  whole tour ends in on_ground (success). It takes off only with the battery above
  'min_battery'. The pilot's switch takes over at any time; handed back in the air, the tour
  resumes the step it was in (flight.history).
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
    description: The pilot's switch takes the vehicle back in every state off the ground; the tour goes on when the pilot hands back in the air.
  - when: battery.percent < $min_battery
    to: emergency_landing
    except: [landed, emergency_landing, manual_control, on_ground, landed_early, aborted]
    description: A low battery lands the vehicle, and the tour does not count as done.
states:
  landed:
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
    with: {height: 1.2 m}
    transitions:
      - outcome: done
        to: flight
      - outcome: manual
        to: manual_control
      - outcome: not_armed
        to: aborted
      - outcome: diverged
        to: emergency_landing
  flight:
    description: >
      The tour itself: climb, the two legs, back over the start, hover. It remembers the step
      it was in (history: shallow), so the pilot's hand-back resumes that step (its behavior
      starts again from where the vehicle is: a leg's relative waypoints count from there)
      instead of skipping what is left of the tour.
    history: shallow
    initial: climbing
    states:
      climbing:
        description: Up to the cruise height with the acceleration-based controller.
        behavior: goto
        with: {z: $cruise_height, controller: accel}
        transitions:
          - outcome: reached
            to: touring
          - outcome: diverged
            to: returning
            do:
              - set: {cut_short: true}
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
            do:
              - set: {cut_short: true}
      returning:
        description: Back over the start, an absolute goto with the acceleration controller.
        behavior: goto
        with: {x: 0 m, z: 1.2 m, controller: accel}
        transitions:
          - outcome: reached
            to: hovering
          - outcome: diverged
            to: emergency_landing
      hovering:
        behavior: hover
        with: {duration: 2 s}
        transitions:
          - outcome: done
            to: landing
          - outcome: diverged
            to: emergency_landing
  landing:
    behavior: land
    transitions:
      - outcome: done
        when: var.cut_short
        to: landed_early
        description: A leg diverged on the way.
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
    description: The safe state - land where the vehicle is; the tour was cut short.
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
      The pilot flies. When the switch returns to SDK in the air the tour goes on from the
      step it was in (flight.history: the leg being flown, or the climb if the pilot took over
      during the take-off), unless it was already cut short: then the vehicle lands again.
    transitions:
      - when: autopilot.sdk_mode and pose.z > 0.5 m and not var.cut_short for 1 s
        to: flight.history
      - when: autopilot.sdk_mode and pose.z > 0.5 m and var.cut_short for 1 s
        to: emergency_landing
      - when: autopilot.sdk_mode for 1 s
        to: aborted
  on_ground:
    description: Landed after the whole tour.
    final: success
  landed_early:
    description: On the ground after a tour cut short (a diverged leg, a low battery, an abort, a failure).
    final: failure
  aborted:
    final: failure
