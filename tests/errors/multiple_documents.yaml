missionlang: 1
name: two_docs
initial: finished
states:
  finished:
    final: success
---
missionlang: 1
name: second
