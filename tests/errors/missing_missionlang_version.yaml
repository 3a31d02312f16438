name: no_version
initial: finished
states:
  finished:
    final: success
