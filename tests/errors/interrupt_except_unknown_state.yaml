missionlang: 1
name: interrupt_except
initial: idle
interrupts:
  - when: battery.percent < 25 %
    to: landing
    except: [landing, idel]
states:
  idle:
    transitions:
      - after: 5 s
        to: landing
  landing:
    final: success
