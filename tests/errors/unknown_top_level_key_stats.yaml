missionlang: 1
name: typo
initial: finished
stats:
  finished:
    final: success
