missionlang: 1
name: latin1
description: "Preflight ÿþ check"
initial: finished
states:
  finished:
    final: success
