missionlang: 1
name: guard_param
params:
  min_battery: 25 %
initial: idle
states:
  idle:
    transitions:
      - when: battery.percent < $min_batt
        to: finished
  finished:
    final: success
