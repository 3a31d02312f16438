missionlang: 1
name: interrupt_signal
initial: idle
interrupts:
  - when: not autopilot.sdk_mod
    to: finished
states:
  idle:
    transitions:
      - after: 5 s
        to: finished
  finished:
    final: success
