missionlang: 1
name: rate_zero
rate: 0 Hz
initial: finished
states:
  finished:
    final: success
