missionlang: 1
name: guard_import
initial: idle
states:
  idle:
    transitions:
      - when: "__import__('os').system('ls')"
        to: finished
  finished:
    final: success
