"""Generated missions for benchmarks: a chain of N states exercising the whole language."""

from __future__ import annotations


def chain_mission(n_states: int) -> str:
    """A mission of ``n_states`` states: behaviors with params, outcomes, timeouts, guards with
    units and ``for``, retries, recovery edges, events, interrupts and composites of 10."""
    lines = [
        "missionlang: 1",
        f"name: chain_{n_states}",
        "rate: 50 Hz",
        "params:",
        "  settle: 200 ms",
        "  timeout: {default: 20 s, unit: s, min: 1 s, max: 60 s}",
        "  low_battery: 25 %",
        "events: {go: next step, stop: halt}",
        "initial: s0",
        "safe_state: safe",
        "interrupts:",
        "  - when: battery.percent < $low_battery",
        "    to: safe",
        "    except: [safe]",
        "  - event: stop",
        "    to: safe",
        "states:",
    ]
    # Groups of ten states (a composite, its children, its final state), the last group one
    # child short to leave room for 'safe': n_states states in all for n_states >= 20.
    groups = max(2, n_states // 10)
    count = 0
    for g in range(groups):
        children = 8 if g + 1 < groups else max(1, 8 - (groups * 10 - n_states + 1))
        nxt = f"s{g + 1}" if g + 1 < groups else "safe"
        lines += [
            f"  s{g}:",
            "    initial: c0",
            "    transitions:",
            "      - outcome: done",
            f"        to: {nxt}",
            "      - after: $timeout",
            "        to: safe",
            "        recovery: true",
            "    states:",
        ]
        count += 1
        for c in range(children):
            last = c == children - 1
            lines += [
                f"      c{c}:",
                "        behavior: wait",
                "        with: {duration: $settle}",
                "        enter: [{log: step}]",
                "        transitions:",
                "          - outcome: done",
                "            when: pose.z > 0.5 m and abs(velocity.z) < 0.2 m/s",
                f"            to: {'finished' if last else f'c{c + 1}'}",
                "          - when: estimator.contact_force > 2 N for 300 ms",
                f"            to: c{c}",
                "            recovery: true",
                f"            retry: {{max: 3, then: {'finished' if last else f'c{c + 1}'}}}",
                "          - event: go",
                f"            to: {'finished' if last else f'c{c + 1}'}",
            ]
            count += 1
        lines += ["      finished:", "        final: success"]
    lines += ["  safe:", "    final: failure"]
    count += groups + 1  # the 'finished' state of each group, and 'safe'
    assert count == n_states or n_states < 20, (count, n_states)
    return "\n".join(lines) + "\n"
