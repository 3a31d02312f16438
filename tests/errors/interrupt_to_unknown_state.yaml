missionlang: 1
name: interrupt_target
initial: idle
interrupts:
  - when: battery.percent < 25 %
    to: landng
states:
  idle:
    transitions:
      - after: 5 s
        to: landing
  landing:
    final: success
