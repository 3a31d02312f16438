missionlang: 1
name: no_states
initial: idle
states: {}
