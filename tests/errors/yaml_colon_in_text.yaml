missionlang: 1
name: colon
description: Wait, then land. Note: check the battery first
initial: finished
states:
  finished:
    final: success
