# yaml-language-server: $schema=../schemas/mission.schema.json
missionlang: 1
name: sensor_place
description: >
  The paper's remote sensor placement (section VII; the original's sensor-place machine,
  aa §4.5). It starts landed, as the original's machine does, holding an adhesive sensor at the
  end of its stretched arm: when the pilot has handed over, it takes off with the sensor held
  out (launch; the original folds the arm first, but it carries no payload), then finds the
  wall's region of interest with the depth sensor (tracking: a plane fit), servos to a pose in
  front of it (pre_place), presses the sensor on until the contact-force estimate shows the wall
  pushing back (place), pulls back gently (checking: a stuck sensor pulls the vehicle towards the
  wall, so the estimate turns positive), then releases it and backs off (post_place), flies home
  and lands (touchdown). A press that times out or a sensor that does not hold goes back to
  pre_place and tries again, at most 'retries' times; a check that cannot decide lets go of the
  sensor (unconfirmed) rather than fly off with it. The thrust-gain estimate is frozen while pressing, so
  the push is not absorbed into it, as the original does. Leaving the wall always lets go of
  the sensor first: the pilot's hand-back, a low battery, an abort and a lost arm power near the
  wall go through post_place (release, back away) before flying home. Only a sensor the check
  confirmed on the wall, in a run nothing aborted, ends in done (success).
rate: 50 Hz
adapter: sim
world: worlds/wall_sensor.yaml
params:
  autonomous:
    default: true
    description: Take off on its own once the pilot has handed over; --events and --interactive turn it off (then 'takeoff').
  retries: {default: 3, min: 1, description: How many times a placing starts again after a failure.}
  stand_off: {default: -0.8 m, unit: m, max: 0 m, description: Where pre_place holds the vehicle in front of the region (along its normal).}
  press_timeout: {default: 15 s, unit: s, min: 1 s, description: How long a press may take to make contact.}
  check_timeout: {default: 8 s, unit: s, min: 1 s, description: How long the adhesion check may take.}
  home_x: {default: 0 m, unit: m, description: Where the vehicle lands at the end (x).}
  height: {default: 1.5 m, unit: m, min: 0.8 m, max: 3 m, description: Height to fly home at.}
  min_battery: {default: 30 %, unit: '%', min: 0 %, max: 100 %, description: Below this charge the vehicle lands.}
events:
  takeoff:
    description: Take off (when not autonomous).
    only: [landed]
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
  placed: false
  at_wall: false
  cut_short: false
initial: landed
safe_state: emergency_exit
interrupts:
  - when: not autopilot.sdk_mode and var.at_wall
    to: manual_control
    except: [landed, manual_control, touchdown, done, aborted, landed_without_sensor]
    resume: true
    do:
      - release
      - log: the pilot took over at the wall, letting go of the sensor
    description: >
      The pilot's switch at the wall: let go of the sensor at once, so the pilot flies a free
      vehicle and not one tied to a sensor stuck on the wall (fault matrix, seed 2: a 10 s
      take-over during the adhesion check, the gripper still holding the stuck sensor, pulled
      the vehicle over into the wall under the pilot). The sensor stays on the wall if it
      stuck; the hand-back then backs away and flies home, as below.
  - when: not autopilot.sdk_mode
    to: manual_control
    except: [landed, manual_control, touchdown, done, aborted, landed_without_sensor]
    resume: true
    description: >
      The pilot's switch takes the vehicle back in every state off the ground; when the pilot
      hands back the mission goes on: it lets go of the sensor if it was at the wall, and flies
      home.
  - event: abort
    when: var.at_wall
    to: post_place
    except: [landed, post_place, retreating, going_home, touchdown, emergency_exit, done, aborted, landed_without_sensor]
    do:
      - set: {cut_short: true}
      - log: aborted at the wall, letting go of the sensor
    description: An abort once the sensor has been at the wall lets go of it and backs away before flying home.
  - event: abort
    to: going_home
    except: [landed, post_place, retreating, going_home, touchdown, emergency_exit, done, aborted, landed_without_sensor]
    do:
      - set: {cut_short: true}
    description: An abort before the wall flies home with the sensor and lands; the run does not count as done.
  - when: not arm.powered and var.at_wall for 300 ms
    to: post_place
    except: [landed, launch, post_place, retreating, going_home, touchdown, emergency_exit, manual_control, done, aborted, landed_without_sensor]
    do:
      - log: arm power lost at the wall, letting go of the sensor
    description: >
      Without arm power nothing can be pressed or checked (the original's policy in
      pick_place): at the wall, let go of the sensor, back away and fly home, instead of trying
      again until the retries run out.
  - when: not arm.powered and not var.at_wall for 300 ms
    to: going_home
    # launch.taking_off is not excepted: a sensor arm that sagged during the climb stays
    # sagged once the power is back (nothing stretches it again) and the press that followed
    # pitched the vehicle over (found by the fault matrix); on the ground the stretch itself
    # ends 'unpowered' and launch lands
    except: [landed, launch.arm_pre_takeoff_folding, post_place, retreating, going_home, touchdown, emergency_exit, manual_control, done, aborted, landed_without_sensor]
    do:
      - log: arm power lost before the wall, flying home with the sensor
    description: Before the wall, a lost arm power flies home with the sensor and lands.
  - when: not imu.healthy or not position.healthy for 2 s
    to: emergency_exit
    except: [landed, touchdown, emergency_exit, manual_control, done, aborted, landed_without_sensor]
    do:
      - log: the IMU or the position has been invalid for 2 s, leaving
    description: >
      A sensor that stays unhealthy (NaN, out of range, frozen) ends the placing: the safe
      state lets go of the sensor if the vehicle is at the wall and lands at home; a shorter
      outage is flown through on the held last good values (S25).
  - when: battery.percent < $min_battery
    to: going_home
    except: [landed, going_home, touchdown, emergency_exit, manual_control, done, aborted, landed_without_sensor,
             place, checking, post_place, retreating]
    description: >
      A low battery sends the vehicle home to land. At the wall (place, checking) the states'
      own edges let go of the sensor and back away first, and post_place and retreating go
      home anyway: flying home with the sensor stuck on the wall would tie the vehicle to it.
states:
  landed:
    description: On the ground, motors off, the sensor held out; take off when the pilot has handed over.
    transitions:
      - when: $autonomous and autopilot.sdk_mode and battery.percent >= $min_battery for 1 s
        to: launch
      - event: takeoff
        when: autopilot.sdk_mode and battery.percent >= $min_battery
        to: launch
      - event: abort
        to: aborted
        description: Aborted before take-off; nothing flew.
      - after: 10 min
        to: aborted
  launch:
    description: Take off with the sensor held out in front (the arm stays stretched; folding it would sweep the sensor through the ground).
    use: lib/launch.yaml
    with: {height: $height, arm_action: stretch}
    transitions:
      - outcome: done
        to: tracking
      - outcome: failed
        to: touchdown
  tracking:
    description: Fit the plane of the wall's region of interest from the depth sensor.
    behavior: track_roi
    transitions:
      - outcome: tracked
        to: pre_place
      - outcome: lost
        to: going_home
  pre_place:
    description: Servo to the stand-off in front of the region, facing it.
    enter:
      # Thaw the thrust gain that place froze: a retry flies here from place or checking, and
      # with kt frozen the battery's sag would pull the vehicle down (the original's
      # PreSensorPlaceAction resets the mixing gain too).
      - estimator: {thrust_gain: default}
    behavior: visual_servo
    with: {frame: surface, x: $stand_off, z: 0.1 m}
    transitions:
      - outcome: reached
        to: place
      - outcome: lost
        to: tracking
        recovery: true
        retry: {max: $retries, then: going_home}
      - when: var.at_wall and estimator.contact_force > 3 N for 1.5 s
        to: post_place
        description: >
          Back from a press or a check, something holds the vehicle (the sensor stuck on the
          wall after a check that misjudged it, still in the gripper): let go now. Hanging on
          pins the vehicle to the wall through the stiff arm, its autopilot's disturbance
          observer winds up, and once it lets go the vehicle pitches over into the wall
          (found by the fault matrix, a 3 m/s gust towards the wall).
      - after: 25 s
        to: post_place
        description: >
          The stand-off is out of reach (a push, or a sensor stuck on the wall that holds the
          vehicle there): let go of it and back away before flying home.
  place:
    description: Press the sensor onto the wall until the wall pushes back.
    enter:
      - estimator: {thrust_gain: freeze, contact_force: reset}
      - set: {at_wall: true}
    exit:
      # The freeze lasts only while the sensor is pressed or checked: whatever ends it (a low
      # battery, the pilot's switch) flies on with the estimate adapting again.
      - estimator: {thrust_gain: default}
    behavior: press
    transitions:
      - when: battery.percent < $min_battery
        to: post_place
        description: A low battery; let go of the sensor and back away before flying home.
      - outcome: contact
        to: checking
      - after: $press_timeout
        to: pre_place
        recovery: true
        retry: {max: $retries, then: post_place}
        description: No contact in time; back off and press again.
  checking:
    description: Pull back gently; a stuck sensor pulls the vehicle towards the wall.
    enter:
      - estimator: {thrust_gain: freeze, contact_force: reset}
    exit:
      - estimator: {thrust_gain: default}
    behavior: check_adhesion
    transitions:
      - when: battery.percent < $min_battery
        to: post_place
        description: A low battery; let go of the sensor and back away before flying home.
      - outcome: adhered
        to: post_place
        do:
          - set: {placed: true}
      - outcome: detached
        to: pre_place
        recovery: true
        retry: {max: $retries, then: post_place}
        description: The sensor did not hold; press it on again.
      - after: $check_timeout
        to: post_place
        description: >
          The check could not decide: the sensor may be stuck on the wall, and flying back to
          pre_place with it in the gripper pins the vehicle to the wall through the stiff arm
          (it pitched over into the wall in sim). Let go of it and back away; the placing
          counts as unconfirmed.
  post_place:
    description: Let go of the sensor (or of the attempt) and back away from the wall.
    enter:
      - estimator: {thrust_gain: default}
    behavior: release
    transitions:
      - outcome: released
        to: retreating
      - after: 5 s
        to: retreating
  retreating:
    description: Back off from the wall to a safe distance.
    enter:
      - set: {at_wall: false}  # post_place let go of the sensor
    behavior: retreat
    transitions:
      - outcome: done
        to: going_home
      - outcome: diverged
        to: going_home
      - after: 15 s
        to: going_home
  going_home:
    description: Fly back over the landing point.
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
  touchdown:
    use: lib/touchdown.yaml
    transitions:
      - outcome: done
        when: var.placed and not var.cut_short
        to: done
      - outcome: done
        to: landed_without_sensor
      - outcome: failed
        to: aborted
  emergency_exit:
    description: >
      The safe state (a failure nothing handles; an abort while landing is reported and the
      landing goes on): let go of the sensor and back away if the vehicle is at the wall, fly
      home and land. The run does not count as done.
    enter:
      - set: {cut_short: true}
      - estimator: {thrust_gain: default}
    initial: leaving
    states:
      leaving:
        transitions:
          - when: not autopilot.armed
            to: on_ground
            description: Still on the ground (before take-off, or after a landing), motors off.
          - when: var.at_wall
            to: letting_go
          - when: not var.at_wall
            to: flying_home
      letting_go:
        behavior: release
        transitions:
          - outcome: released
            to: backing_away
          - after: 5 s
            to: backing_away
      backing_away:
        enter:
          - set: {at_wall: false}
        behavior: retreat
        transitions:
          - outcome: done
            to: flying_home
          - outcome: diverged
            to: flying_home
          - after: 15 s
            to: flying_home
      flying_home:
        behavior: goto
        with: {x: $home_x, z: $height}
        transitions:
          - outcome: reached
            to: landing
          - outcome: diverged
            to: landing
          - after: 30 s
            to: landing
      landing:
        use: lib/touchdown.yaml
        transitions:
          - outcome: done
            to: on_ground
          - outcome: failed
            to: not_landed
      on_ground:
        final: success
      not_landed:
        final: failure
    transitions:
      - outcome: done
        to: aborted
      - outcome: failed
        to: aborted
  manual_control:
    description: >
      The pilot flies; when the switch returns to SDK in the air, let go of the sensor and back
      away if the vehicle was at the wall (the gripper would tie it to a stuck sensor), then fly
      home and land. Meanwhile the operator may switch the arm off and on and fold it
      (the original's manual-control arm commands).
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
      - when: autopilot.sdk_mode and pose.z > 0.5 m and var.at_wall for 1 s
        to: post_place
      - when: autopilot.sdk_mode and pose.z > 0.5 m for 1 s
        to: going_home
      - after: 10 min
        to: aborted
  done:
    final: success
  aborted:
    final: failure
  landed_without_sensor:
    description: On the ground, the sensor not placed.
    final: failure
