missionlang: 1
name: pick place
initial: finished
states:
  finished:
    final: success
