# yaml-language-server: $schema=../schemas/mission.schema.json
missionlang: 1
name: pick_place
description: >
  The paper's pick-and-place (section VI, Fig. 6; the original's pick-place machine, aa §4.4)
  with its fault-recovery loop. From the ground: fold the arm and take off (launch), ready the
  arm, then for each package on the table: choose the closest one not yet on its slot
  (waiting_for_pick; a shelf marker is never chosen), servo to the pre-pick pose over its marker
  (pre_pick), poke until the magnet holds (pick), climb (reaching_post_pick_waypoint), servo to
  its slot (pre_place), put it down and release (place), and fly back over the table
  (reaching_post_place_waypoint, returning). When no package is left, fold the arm and land (touchdown).
  Recovery: a lost marker or a grip that does not hold in time goes back over the table
  (reset_visual_servoing) and tries again, each at most 'pick_retries' times; a placing that
  fails tries again 'place_retries' times; a package dropped on the way is picked again; a step
  whose retries are used up flies home and lands (giving_up). Safety: the pilot's switch takes
  over at any time (manual_control) and hands back to hovering, a low battery flies back over
  the take-off point (putting a held package down on clear ground beside it) and lands there
  (low_battery_home), a critical one lands where the vehicle is, losing the arm's power goes to hovering until it comes back (an arm that sagged elbow-down is folded first, refolding_arm), the operator's 'land' flies home
  and lands from any state in the air, and an abort or a failure nothing handles lands where the
  vehicle is (emergency_touchdown). Only a run that placed every package and was not cut short
  (no give-up, 'land', abort or low battery) ends in done (success).
  The original's quirks are fixed: no retry event is dropped (every failure has an edge and a
  bound), low battery lands, take-off respects the pilot's switch, destination markers are never
  picked, and an aborted pick releases the magnet.
rate: 50 Hz
adapter: sim
params:
  autonomous:
    default: true
    description: Raise its own take-off and pick decisions; --events and --interactive turn it off.
  height: {default: 1.3 m, unit: m, min: 0.8 m, max: 3 m, description: Take-off and search height.}
  home_x: {default: 0 m, unit: m, description: Where the vehicle lands at the end (x).}
  search_x: {default: 0 m, unit: m, description: Where the vehicle looks for packages (x).}
  # 0.5 m (was 0.6 m): from x 0.6 m, z 1.7 m the blue package's marker (x 1.5 m) lies at the
  # lower edge of the nose camera's view (53 deg down, the image's edge at 53.4 deg for a level
  # vehicle): a vehicle holding the pose within 1 cm did not see it in three of four seeds in
  # the sim, and landed with it on the table. From 0.5 m it is 49 deg down.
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
  pick_retries: {default: 3, min: 1, description: How many times a pick step starts again after a failure.}
  place_retries: {default: 2, min: 1, description: How many times a placing starts again after a failure.}
  min_battery: {default: 30 %, unit: '%', min: 0 %, max: 100 %, description: Below this charge the vehicle flies back over the take-off point (putting a held package down on clear ground first) and lands.}
  critical_battery: {default: 15 %, unit: '%', min: 0 %, max: 100 %, description: Below this charge there is none to spare for the way back - the vehicle lands where it is.}
  set_down_x: {default: -0.6 m, unit: m, description: Where a low battery puts a held package down (x) - clear ground beside the take-off point and away from the table.}
  set_down_z: {default: 0.9 m, unit: m, min: 0.7 m, max: 3 m, description: The vehicle's height when it lets go there (the package then hangs about 20 cm above the ground).}
events:
  takeoff:
    description: Take off (when not autonomous).
    ignore: [launch, hovering, clearing_for_refold, refolding_arm, waiting_for_pick, searching, pre_pick, pick, reset_visual_servoing, reaching_post_pick_waypoint, pre_place, place, reaching_post_place_waypoint, returning, going_home, giving_up, low_battery_home, touchdown, emergency_touchdown, manual_control]
  pick:
    description: Start picking (when not autonomous).
    ignore: [landed, launch, clearing_for_refold, refolding_arm, waiting_for_pick, searching, pre_pick, pick, reset_visual_servoing, reaching_post_pick_waypoint, pre_place, place, reaching_post_place_waypoint, returning, going_home, giving_up, low_battery_home, touchdown, emergency_touchdown, manual_control]
  land:
    description: Stop and land - fly back over the take-off point and land, the run unfinished.
    ignore: [landed, going_home, giving_up, touchdown, emergency_touchdown, manual_control]
  arm_power_off:
    description: Switch the arm's motors off while the pilot flies (the original's manual-control arm command).
    only: [manual_control]
  arm_power_on:
    description: Switch the arm's motors back on while the pilot flies.
    only: [manual_control]
  fold_arm:
    description: Fold the arm (for landing) while the pilot flies.
    only: [manual_control]
  fold_arm_right_angle:
    description: Fold the arm at a right angle (forearm down) while the pilot flies.
    only: [manual_control]
variables:
  placed: 0
  low_battery: false
  cut_short: false
initial: landed
safe_state: emergency_touchdown
interrupts:
  - when: not autopilot.sdk_mode
    to: manual_control
    except: [landed, manual_control, touchdown, emergency_touchdown, done, aborted, landed_low_battery, landed_unfinished]
    resume: true
    description: The pilot's switch takes the vehicle back in every state off the ground; the mission goes on when the pilot hands back in the air.
  - when: battery.percent < $critical_battery
    to: touchdown
    except: [landed, touchdown, emergency_touchdown, manual_control, done, aborted, landed_low_battery, landed_unfinished]
    do:
      - set: {low_battery: true}
      - release
      - log: battery critical, landing where the vehicle is
    description: >
      A battery with no charge to spare lands the vehicle where it is. A package still held is
      let go of first: landing with it hanging under the arm would set the vehicle down on it.
  - when: battery.percent < $min_battery
    to: low_battery_home
    except: [landed, low_battery_home, touchdown, emergency_touchdown, manual_control, done, aborted, landed_low_battery, landed_unfinished]
    do:
      - set: {low_battery: true}
      - log: low battery, flying back to land
    description: >
      A low battery takes the vehicle back over the take-off point to land, not down onto the
      table or the shelf wherever it is (the original only raised an ignored abort).
  - when: not arm.powered for 300 ms
    to: hovering
    except: [landed, launch, hovering, going_home, giving_up, low_battery_home, touchdown, emergency_touchdown, manual_control, done, aborted, landed_low_battery, landed_unfinished]
    resume: true
    do:
      - release
      - log: arm power lost, hovering
    description: Without arm power nothing can be picked or placed; hover until it is back, then go on.
  - when: not imu.healthy or not position.healthy for 2 s
    to: emergency_touchdown
    except: [landed, touchdown, emergency_touchdown, manual_control, done, aborted, landed_low_battery, landed_unfinished]
    do:
      - log: the IMU or the position has been invalid for 2 s, landing where the vehicle is
    description: >
      A sensor that stays unhealthy (NaN, out of range, frozen) lands the vehicle where it is;
      a shorter outage is flown through on the held last good values (S25).
  - event: land
    to: giving_up
    except: [landed, going_home, giving_up, low_battery_home, touchdown, emergency_touchdown, manual_control, done, aborted, landed_low_battery, landed_unfinished]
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
        when: pose.z > 0.5 m
        to: giving_up
        description: >
          The climb failed in the air (a push diverged it): fly back over the pad and land
          there, not where the push left it (next to the table, whose edge caught the
          landing: fault matrix, seed 1).
      - outcome: failed
        to: touchdown
  hovering:
    description: Hold position with the arm in its pick pose; go on picking when the arm is powered (or on 'pick').
    enter:
      - arm_pose: {x: 18 cm, z: 51 cm}
    behavior: hover
    transitions:
      # An arm that lost its power sagged under its own weight and may hang elbow-down
      # (q2 > 0; every pose of this mission is elbow-up, q2 < -0.3 rad): the Cartesian
      # controller keeps the branch it starts on, so the package would be carried, and put
      # down, with the elbow the wrong way (fault matrix: a package released 35 deg askew fell
      # off the top board). Fold it in joint space first, then take the pose again.
      - when: arm.powered and arm.joint2 > 0.1 rad for 300 ms
        to: clearing_for_refold
        recovery: true
        retry: {max: 3, then: giving_up}
        description: The arm came back from a power loss bent the wrong way; fold it first, clear of the table and the shelf.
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
        to: giving_up
        description: >
          Two minutes without going on (the arm's power not back): fly back over the pad
          and land there, not onto the table or the shelf below (fault matrix, seed 1: a
          landing over the table with a limp arm turned over).
  clearing_for_refold:
    description: >
      Up to 1.7 m where the vehicle is, then across to the pad's x at that height: the sagged
      arm hangs 55 cm below the shoulder, and a fold sweeps it forward, so it is folded in the
      open, not next to the table (the sweep caught the table's edge and threw the vehicle
      into the shelf: fault matrix, seed 1).
    behavior: waypoints
    with: {points: [{z: 1.7 m}, {x: $home_x, z: 1.7 m}]}
    transitions:
      - outcome: reached
        to: refolding_arm
      - outcome: diverged
        to: giving_up
      - after: 40 s
        to: giving_up
  refolding_arm:
    description: Fold the arm in joint space (back onto its elbow-up branch), then hover again.
    behavior: arm
    with: {action: fold}
    transitions:
      - outcome: done
        to: hovering
      - outcome: unpowered
        to: hovering
      - outcome: unreachable
        to: giving_up
      - outcome: timed_out
        to: giving_up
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
        to: reset_visual_servoing
        recovery: true
        retry: {max: $pick_retries, then: giving_up}
      - after: 20 s
        to: reset_visual_servoing
        recovery: true
        retry: {max: $pick_retries, then: giving_up}
  pick:
    description: Poke the magnet onto the mating plate until the grip holds.
    behavior: poke_grasp
    transitions:
      - outcome: grasped
        to: reaching_post_pick_waypoint
      - outcome: lost
        to: reset_visual_servoing
        recovery: true
        retry: {max: $pick_retries, then: giving_up}
      - after: $grip_timeout
        to: reset_visual_servoing
        recovery: true
        retry: {max: $pick_retries, then: giving_up}
        description: The grip timeout (the original's grip_timeout, with a bound on retries).
  reset_visual_servoing:
    description: Let go of anything half-held and fly back over the table to look again.
    enter:
      - release
    behavior: goto
    with: {x: $search_x, z: $height}
    transitions:
      - outcome: reached
        to: waiting_for_pick
      - outcome: diverged
        to: hovering
      - after: 20 s
        to: hovering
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
        to: reset_visual_servoing
        recovery: true
        retry: {max: $pick_retries, then: giving_up}
        description: The package fell off the magnet; pick it again.
      - outcome: diverged
        to: hovering
      - after: 20 s
        to: hovering
  pre_place:
    description: Servo to the pre-place pose in front of the package's slot.
    behavior: visual_servo
    # x -0.8 m, z 0.4 m (was -0.9 m, 0.3 m): from the carry pose the straight reference to
    # the bottom slot's pre-place pose ran the landing gear's rear foot over the table's end
    # (the foot passed the corner at -0.6 to +0.3 cm in the sim, seeds 0-4: a vehicle that
    # tracked it closely was caught there); this clears it by 8 cm, and the placing then comes down
    # 8.5 cm onto the board, so the package's lowest corner passes a board's front edge
    # 5.5 cm above its top (measured on seeds 0-2 and 15; from 0.3 m it passed 1.5-2 cm above
    # with the old flight gains, which pitched the vehicle nose-up there, and 0.2-0.8 cm below,
    # once 3 cm, caught on the edge, when the vehicle tracked the reference closely).
    with: {target: destination, x: -0.8 m, z: 0.4 m, tolerance: 5 cm, lost_after: 4 s}
    transitions:
      - outcome: reached
        to: place
      - when: not gripper.engaged for 500 ms
        to: reset_visual_servoing
        recovery: true
        retry: {max: $pick_retries, then: giving_up}
      - outcome: lost
        to: hovering
        recovery: true
        retry: {max: $place_retries, then: giving_up}
        description: The slot is out of view; hover and try again (still holding the package).
      - after: 25 s
        to: hovering
        recovery: true
        retry: {max: $place_retries, then: giving_up}
  place:
    description: Put the package on its slot and release it.
    behavior: place
    # lost_after 2.5 s (the behavior's default 1.5 s): on the 2 s approach the slot's label
    # hides behind the carried package's marker for 0.82 s on average and up to 1.5 s
    # (61 placements in the sim, seeds 0-19), so 1.5 s sent a good placing back to pre_place.
    with: {lost_after: 2.5 s}
    transitions:
      - outcome: placed
        to: reaching_post_place_waypoint
        do:
          - set: {placed: "var.placed + 1"}
      - outcome: dropped
        to: reset_visual_servoing
        recovery: true
        retry: {max: $pick_retries, then: giving_up}
        description: The package fell off the magnet before the release; pick it again.
      - outcome: lost
        to: pre_place
        recovery: true
        retry: {max: $place_retries, then: giving_up}
      - after: $place_timeout
        to: pre_place
        recovery: true
        retry: {max: $place_retries, then: giving_up}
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
      # A gust or a push threw it off: try again once it has passed. Landing short of home
      # after the third leaves the task as it was: success still needs what touchdown's
      # transitions check.
      - outcome: diverged  # missionlang: disable=L013
        to: going_home
        retry: {max: 2, then: touchdown}
      - after: 30 s
        to: touchdown
  giving_up:
    description: A step failed too often, or the operator asked to land - fly back over the take-off point to land there; the run does not count as done.
    enter:
      - set: {cut_short: true}
    behavior: goto
    with: {x: $home_x, z: $height}
    transitions:
      - outcome: reached
        to: touchdown
      - outcome: diverged  # a gust or a push threw it off: try again once it has passed
        to: giving_up
        retry: {max: 2, then: touchdown}
      - after: 30 s
        to: touchdown
  low_battery_home:
    description: >
      A low battery with charge to spare - back over the take-off point at the flight height,
      clear of the table and the shelf, to land there. A package still in the gripper is put
      down first on clear ground beside it (set_down_x), let go of from low (set_down_z), so
      that the vehicle neither lands on it nor drops it onto the table. Below
      critical_battery the vehicle lands wherever it is instead (an interrupt).
    initial: leaving
    states:
      leaving:
        behavior: goto
        with: {x: $home_x, z: $height}
        transitions:
          - outcome: reached
            when: gripper.engaged
            to: setting_down
          - outcome: reached
            to: over_home
          - outcome: diverged
            to: not_home
      setting_down:
        description: Down beside the take-off point, the package hanging just above the ground.
        behavior: goto
        with: {x: $set_down_x, z: $set_down_z}
        transitions:
          - outcome: reached
            to: clearing
            do:
              - release
              - log: low battery, package put down beside the take-off point
          - outcome: diverged
            to: clearing
            do:
              - release
      clearing:
        description: Back up and over the take-off point, clear of the package.
        behavior: goto
        with: {x: $home_x, z: $height}
        transitions:
          - outcome: reached
            to: over_home
          - outcome: diverged
            to: not_home
      over_home:
        final: success
      not_home:
        final: failure
    transitions:
      - event: land
        to: touchdown
        do:
          - log: the operator asked to land, landing where the vehicle is
      - outcome: done
        to: touchdown
      - outcome: failed
        to: touchdown
      - after: 60 s
        to: touchdown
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
  emergency_touchdown:
    description: The safe state (an abort, a failure nothing handles) - let go of a held package, fold the arm and land where the vehicle is; the run is aborted.
    use: lib/touchdown.yaml
    enter:
      - set: {cut_short: true}
      - release
    transitions:
      - outcome: done
        when: var.low_battery
        to: landed_low_battery
      - outcome: done
        to: aborted
      - outcome: failed
        to: aborted
  manual_control:
    description: >
      The pilot flies; back to hovering when the switch returns to SDK in the air. Meanwhile the
      operator may switch the arm off and on and fold it (the original's manual-control arm
      commands).
    initial: piloted
    states:
      piloted:
        description: The pilot flies; the arm stays where it is.
      folding:
        description: The operator's fold_arm.
        behavior: arm
        with: {action: fold}
        transitions:
          - outcome: done
            to: piloted
          - outcome: unpowered
            to: piloted
          - outcome: unreachable
            to: piloted
          - outcome: timed_out
            to: piloted
      folding_right_angle:
        description: The operator's fold_arm_right_angle.
        behavior: arm
        with: {action: right_angle}
        transitions:
          - outcome: done
            to: piloted
          - outcome: unpowered
            to: piloted
          - outcome: unreachable
            to: piloted
          - outcome: timed_out
            to: piloted
    transitions:
      - event: arm_power_off
        to: manual_control
        do:
          - arm_power: false
          - log: the operator switched the arm off
      - event: arm_power_on
        to: manual_control
        do:
          - arm_power: true
          - log: the operator switched the arm on
      - event: fold_arm
        to: manual_control.folding
      - event: fold_arm_right_angle
        to: manual_control.folding_right_angle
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
