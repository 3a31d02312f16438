# yaml-language-server: $schema=../schemas/mission.schema.json
missionlang: 1
name: sensor_place
description: >
  The paper's remote sensor placement (section VII; the original's sensor-place machine,
  aa §4.5). The vehicle holds an adhesive sensor at the end of its stretched arm. It finds the
  wall's region of interest with the depth sensor (tracking: a plane fit), servos to a pose in
  front of it (pre_place), presses the sensor on until the contact-force estimate shows the wall
  pushing back (place), pulls back gently (checking: a stuck sensor pulls the vehicle towards the
  wall, so the estimate turns positive), then releases it and backs off (post_place), flies home
  and lands. A press that times out or a sensor that does not hold goes back to pre_place and
  tries again, at most 'retries' times. The thrust-gain estimate is frozen while pressing, so
  the push is not absorbed into it, as the original does.
rate: 50 Hz
adapter: sim
world: worlds/wall_sensor.yaml
params:
  retries: {default: 3, min: 1, description: How many times a placing starts again after a failure.}
  stand_off: {default: -0.8 m, unit: m, max: 0 m, description: Where pre_place holds the vehicle in front of the region (along its normal).}
  press_timeout: {default: 15 s, unit: s, min: 1 s, description: How long a press may take to make contact.}
  check_timeout: {default: 8 s, unit: s, min: 1 s, description: How long the adhesion check may take.}
  home_x: {default: 0 m, unit: m, description: Where the vehicle lands at the end (x).}
  height: {default: 1.5 m, unit: m, min: 0.8 m, max: 3 m, description: Height to fly home at.}
  min_battery: {default: 30 %, unit: '%', min: 0 %, max: 100 %, description: Below this charge the vehicle lands.}
variables:
  placed: false
initial: tracking
safe_state: going_home
interrupts:
  - when: not autopilot.sdk_mode
    to: manual_control
    except: [manual_control, touchdown, done, aborted, landed_without_sensor]
    description: The pilot's switch takes the vehicle back in every state off the ground.
  - when: battery.percent < $min_battery
    to: going_home
    except: [going_home, touchdown, manual_control, done, aborted, landed_without_sensor,
             place, checking, post_place, retreating]
    description: >
      A low battery sends the vehicle home to land. At the wall (place, checking) the states'
      own edges let go of the sensor and back away first, and post_place and retreating go
      home anyway: flying home with the sensor stuck on the wall would tie the vehicle to it.
states:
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
      - after: 25 s
        to: post_place
        description: >
          The stand-off is out of reach (a sensor stuck on the wall holds the vehicle there,
          after a check that timed out): let go of it and back away before flying home.
  place:
    description: Press the sensor onto the wall until the wall pushes back.
    enter:
      - estimator: {thrust_gain: freeze, contact_force: reset}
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
        to: pre_place
        recovery: true
        retry: {max: $retries, then: post_place}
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
      - outcome: diverged
        to: touchdown
      - after: 30 s
        to: touchdown
  touchdown:
    use: lib/touchdown.yaml
    transitions:
      - outcome: done
        when: var.placed
        to: done
      - outcome: done
        to: landed_without_sensor
      - outcome: failed
        to: aborted
  manual_control:
    description: The pilot flies; when the switch returns to SDK in the air, fly home and land.
    transitions:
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
