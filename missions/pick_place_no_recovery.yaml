# yaml-language-server: $schema=../schemas/mission.schema.json
missionlang: 1
name: pick_place_no_recovery
description: >
  missions/pick_place.yaml with its recovery edges removed, for campaigns that measure what the
  recovery is worth (missionlang campaign missions/pick_place.yaml --compare
  missions/pick_place_no_recovery.yaml): every failure a recovery edge would retry goes to
  hovering instead, marks the run failed, and the vehicle flies home and lands, leaving the
  packages not yet placed. The pick trusts the gripper's switch as the original's did (no lift
  test, so a failed attach passes as a grasp and is found only when the package is not there).
  The safety policy (pilot switch, low battery, arm power) is the same.
rate: 50 Hz
adapter: sim
params:
  autonomous:
    default: true
    description: Raise its own take-off and pick decisions; --events and --interactive turn it off.
  height: {default: 1.3 m, unit: m, min: 0.8 m, max: 3 m, description: Take-off and search height.}
  home_x: {default: 0 m, unit: m, description: Where the vehicle lands at the end (x).}
  search_x: {default: 0 m, unit: m, description: Where the vehicle looks for packages (x).}
  # The same poses as missions/pick_place.yaml (its comments say why they are where they are).
  search2_x: {default: 0.5 m, unit: m, description: The second pose to look from (x).}
  search2_z: {default: 1.7 m, unit: m, min: 0.8 m, max: 3 m, description: The second pose to look from (z).}
  carry_x: {default: 1.4 m, unit: m, description: Where to climb to with a package (x).}
  carry_height: {default: 2.1 m, unit: m, min: 0.8 m, max: 3 m, description: Height to climb to with a package (the shelf's slot markers are in view from there).}
  package_count: {default: 3, min: 1, description: How many packages the mission places before it counts as done.}
  groups:
    description: The place groups - each shelf slot's marker and the package markers that go there.
    default:
      - {destination: 21, packages: [11]}
      - {destination: 22, packages: [12]}
      - {destination: 23, packages: [13]}
  grip_timeout: {default: 15 s, unit: s, min: 1 s, description: How long a pick may poke before it starts again.}
  place_timeout: {default: 20 s, unit: s, min: 1 s, description: How long a placing may take before it starts again.}
  min_battery: {default: 30 %, unit: '%', min: 0 %, max: 100 %, description: Below this charge the vehicle lands.}
events:
  takeoff:
    description: Take off (when not autonomous).
    ignore: [launch, hovering, waiting_for_pick, searching, pre_pick, pick, reaching_post_pick_waypoint, pre_place, place, reaching_post_place_waypoint, returning, going_home, giving_up, touchdown, emergency_touchdown, manual_control]
  pick:
    description: Start picking (when not autonomous).
    ignore: [landed, launch, waiting_for_pick, searching, pre_pick, pick, reaching_post_pick_waypoint, pre_place, place, reaching_post_place_waypoint, returning, going_home, giving_up, touchdown, emergency_touchdown, manual_control]
  land:
    description: Stop and land - fly back over the take-off point and land, the run unfinished.
    ignore: [landed, going_home, giving_up, touchdown, emergency_touchdown, manual_control]
variables:
  placed: 0
  low_battery: false
  failed: false
  cut_short: false
initial: landed
safe_state: emergency_touchdown
interrupts:
  - when: not autopilot.sdk_mode
    to: manual_control
    except: [landed, manual_control, touchdown, emergency_touchdown, done, aborted, landed_low_battery, landed_unfinished]
    resume: true
    description: The pilot's switch takes the vehicle back in every state off the ground; the mission goes on when the pilot hands back in the air.
  - when: battery.percent < $min_battery
    to: touchdown
    except: [landed, touchdown, emergency_touchdown, manual_control, done, aborted, landed_low_battery, landed_unfinished]
    do:
      - set: {low_battery: true}
      - log: low battery, landing
    description: A low battery lands the vehicle (the original only raised an ignored abort).
  - when: not arm.powered for 300 ms
    to: hovering
    except: [landed, launch, hovering, going_home, giving_up, touchdown, emergency_touchdown, manual_control, done, aborted, landed_low_battery, landed_unfinished]
    resume: true
    do:
      - release
      - log: arm power lost, hovering
    description: Without arm power nothing can be picked or placed; hover until it is back, then go on.
  - event: land
    to: giving_up
    except: [landed, going_home, giving_up, touchdown, emergency_touchdown, manual_control, done, aborted, landed_low_battery, landed_unfinished]
    do:
      - log: the operator asked to land
    description: The operator's 'land', from every state in the air; the run ends unfinished.
states:
  landed:
    description: On the ground, motors off; take off when the pilot has handed over.
    transitions:
      - when: $autonomous and autopilot.sdk_mode and battery.percent >= $min_battery for 1 s
        to: launch
      - event: takeoff
        when: autopilot.sdk_mode and battery.percent >= $min_battery
        to: launch
      - after: 10 min
        to: aborted
  launch:
    use: lib/launch.yaml
    with: {height: $height}
    transitions:
      - outcome: done
        to: hovering
      - outcome: failed
        to: touchdown
  hovering:
    description: Hold position with the arm in its pick pose; go on picking when the arm is powered (or on 'pick').
    enter:
      - arm_pose: {x: 18 cm, z: 51 cm}
    behavior: hover
    transitions:
      - when: var.failed for 1 s
        to: going_home
        description: A step failed; without recovery the run ends here.
      - when: $autonomous and arm.powered and gripper.engaged for 1 s
        to: pre_place
        description: Still holding a package (after a fault), so place it first.
      - when: $autonomous and arm.powered and not gripper.engaged for 1 s
        to: waiting_for_pick
      - event: pick
        when: arm.powered and not gripper.engaged
        to: waiting_for_pick
      - outcome: diverged
        to: touchdown
      - after: 2 min
        to: touchdown
  waiting_for_pick:
    description: Choose the closest visible package not yet on its slot (never a slot marker).
    behavior: select_package
    with: {groups: $groups, timeout: 3 s}
    transitions:
      - when: var.placed >= $package_count
        to: going_home
        description: Every package is on its slot.
      - outcome: selected
        to: pre_pick
      - outcome: none_visible
        to: searching
        retry: {max: 1, then: giving_up}
        description: None in view; look from closer once, then land (none is left).
  searching:
    description: Look for packages from a second pose, closer to and higher over the table.
    behavior: goto
    with: {x: $search2_x, z: $search2_z}
    transitions:
      - outcome: reached
        to: waiting_for_pick
      - outcome: diverged
        to: hovering
      - after: 20 s
        to: hovering
  pre_pick:
    description: Servo to the pre-pick pose over the package's marker.
    behavior: visual_servo
    with: {x: -0.65 m, z: 0.4 m, tolerance: 4 cm}
    transitions:
      - outcome: reached
        to: pick
      - outcome: lost
        to: hovering
        do:
          - set: {failed: true}
      - after: 20 s
        to: hovering
        do:
          - set: {failed: true}
  pick:
    description: Poke the magnet onto the mating plate until the switch holds (the original's check, which a failed attach can pass).
    behavior: poke_grasp
    with: {confirm: false}
    transitions:
      - outcome: grasped
        to: reaching_post_pick_waypoint
      - outcome: lost
        to: hovering
        do:
          - set: {failed: true}
      - after: $grip_timeout
        to: hovering
        do:
          - set: {failed: true}
        description: The grip timeout (the original's grip_timeout, with a bound on retries).
  reaching_post_pick_waypoint:
    description: Climb with the package to where the slots are in view; the thrust-gain estimate adapts fast to its mass.
    enter:
      - estimator: {thrust_gain: pickup}
    exit:
      - estimator: {thrust_gain: default}
    behavior: goto
    with: {x: $carry_x, z: $carry_height}
    transitions:
      - outcome: reached
        to: pre_place
      - when: not gripper.engaged for 500 ms
        to: hovering
        do:
          - set: {failed: true}
        description: The package fell off the magnet; pick it again.
      - outcome: diverged
        to: hovering
      - after: 20 s
        to: hovering
  pre_place:
    description: Servo to the pre-place pose in front of the package's slot.
    behavior: visual_servo
    with: {target: destination, x: -0.8 m, z: 0.4 m, tolerance: 5 cm, lost_after: 4 s}
    transitions:
      - outcome: reached
        to: place
      - when: not gripper.engaged for 500 ms
        to: hovering
        do:
          - set: {failed: true}
      - outcome: lost
        to: hovering
        do:
          - set: {failed: true}
        description: The slot is out of view; hover and try again (still holding the package).
      - after: 25 s
        to: hovering
        do:
          - set: {failed: true}
  place:
    description: Put the package on its slot and release it.
    behavior: place
    with: {lost_after: 2.5 s}
    transitions:
      - outcome: placed
        to: reaching_post_place_waypoint
        do:
          - set: {placed: "var.placed + 1"}
      - outcome: dropped
        to: hovering
        do:
          - set: {failed: true}
      - outcome: lost
        to: hovering
        do:
          - set: {failed: true}
      - after: $place_timeout
        to: hovering
        do:
          - set: {failed: true}
  reaching_post_place_waypoint:
    description: Back off from the shelf and up, clear of its boards and of the table.
    behavior: waypoints
    with: {points: [{x: -0.3 m, z: 0.5 m}], relative: true}
    transitions:
      - outcome: reached
        to: returning
      - outcome: diverged
        to: hovering
      - after: 20 s
        to: hovering
  returning:
    description: Back over the table, to look for the next package.
    behavior: goto
    with: {x: $search_x, z: $height}
    transitions:
      - outcome: reached
        to: waiting_for_pick
      - outcome: diverged
        to: hovering
      - after: 25 s
        to: hovering
  going_home:
    description: Back over the take-off point, clear of the table, to land there.
    behavior: goto
    with: {x: $home_x, z: $height}
    transitions:
      - outcome: reached
        to: touchdown
      - outcome: diverged
        to: touchdown
      - after: 30 s
        to: touchdown
  giving_up:
    description: No package left in view, or the operator asked to land - fly back over the take-off point to land there; the run does not count as done.
    enter:
      - set: {cut_short: true}
    behavior: goto
    with: {x: $home_x, z: $height}
    transitions:
      - outcome: reached
        to: touchdown
      - outcome: diverged
        to: touchdown
      - after: 30 s
        to: touchdown
  emergency_touchdown:
    description: The safe state (an abort, a failure nothing handles) - fold the arm and land where the vehicle is; the run is aborted.
    use: lib/touchdown.yaml
    enter:
      - set: {cut_short: true}
    transitions:
      - outcome: done
        when: var.low_battery
        to: landed_low_battery
      - outcome: done
        to: aborted
      - outcome: failed
        to: aborted
  touchdown:
    use: lib/touchdown.yaml
    transitions:
      - outcome: done
        when: var.low_battery
        to: landed_low_battery
      - outcome: done
        when: var.placed >= $package_count and not var.cut_short
        to: done
      - outcome: done
        to: landed_unfinished
      - outcome: failed
        to: aborted
  manual_control:
    description: The pilot flies; back to hovering when the switch returns to SDK in the air.
    transitions:
      - when: autopilot.sdk_mode and pose.z > 0.5 m for 1 s
        to: hovering
      - when: autopilot.sdk_mode and pose.z <= 0.5 m for 1 s
        to: landed
  done:
    final: success
  aborted:
    final: failure
  landed_low_battery:
    final: failure
  landed_unfinished:
    description: On the ground with packages left on the table.
    final: failure
