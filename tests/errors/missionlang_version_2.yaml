missionlang: 2
name: v2
initial: finished
states:
  finished:
    final: success
