# yaml-language-server: $schema=../schemas/mission.schema.json
missionlang: 1
name: preflight
description: >
  Pre-flight checklist on the ground before a field day: wait for the pilot to hand over
  control (SDK switch), run the platform checks (battery, arm power, sensors), then wait for the
  operator's 'go'. Ends in success when everything is ready, in failure when a check fails its
  retries or the pilot keeps manual control.
rate: 50 Hz
params:
  handover_timeout:
    default: 60 s
    unit: s
    min: 5 s
    max: 10 min
    description: How long the pilot has to flip the SDK switch.
  min_battery: {default: 60 %, unit: "%", description: Battery needed to start a mission.}
  settle: 500 ms
events:
  go:
    description: Operator confirms the mission may start (taken once the checks have passed; before that it is logged as unhandled, and the operator sends it again).
    ignore: [waiting_for_handover, settling, checks]
  cancel: Operator cancels the checklist.
initial: waiting_for_handover
safe_state: aborted
interrupts:
  - event: cancel
    to: aborted
    except: [aborted, ready]
    description: The operator can stop the checklist at any time.
states:
  waiting_for_handover:
    description: The pilot holds the RC; missionlang may only act in SDK mode.
    enter:
      - log: waiting for the pilot to switch to SDK mode
    transitions:
      - when: autopilot.sdk_mode for 1 s
        to: settling
      - after: $handover_timeout
        to: aborted
  settling:
    behavior: wait
    with: {duration: $settle}
    transitions:
      - outcome: done
        to: checks
  checks:
    use: lib/platform_checks.yaml
    with: {min_battery: $min_battery}
    transitions:
      - outcome: done
        to: waiting_for_go
      - outcome: failed
        to: aborted
      - when: not autopilot.sdk_mode
        to: waiting_for_handover
        recovery: true
        retry: {max: 2, then: aborted}
  waiting_for_go:
    transitions:
      - event: go
        when: battery.percent >= $min_battery and arm.powered
        to: ready
        do:
          - log: operator confirmed
      - after: 5 min
        to: aborted
  ready:
    final: success
  aborted:
    final: failure
