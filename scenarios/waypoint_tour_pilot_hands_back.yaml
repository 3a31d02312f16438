# yaml-language-server: $schema=../schemas/scenario.schema.json
scenario: 2
name: waypoint_tour_pilot_hands_back
description: >
  The pilot takes over during the first leg and hands back 4 s later: the tour resumes the leg
  it was flying (flight.history), flies the rest and lands on_ground. Before the tour had a
  history, the hand-back went to hovering and landed where the pilot had left the vehicle, the
  rest of the leg and the return never flown (on seed 0 that landing ended in aborted).
mission: ../missions/waypoint_tour.yaml
adapter: sim
until: 90 s
timeline:
  - {at: {entered: flight.touring, plus: 2 s}, fault: pilot_takeover, until: {entered: flight.touring, plus: 6 s}}
expect:
  - {state: manual_control, within: [{entered: flight.touring, plus: 2 s}, {entered: flight.touring, plus: 2.1 s}]}
  - {sequence: [flight.climbing, flight.touring, manual_control, flight.touring, flight.returning, flight.hovering, landing]}
  - {state: flight.touring, count: 2}
  - {state: flight.climbing, count: 1}
  - {state: flight.returning, count: 1}
  - {final_state: on_ground}
  - {final: success}
