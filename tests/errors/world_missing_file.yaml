missionlang: 1
name: no_world
world: worlds/table_shelf.yaml
initial: finished
states:
  finished:
    final: success
