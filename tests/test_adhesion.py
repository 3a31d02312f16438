"""The adhesive payload (sim/adhesion.py) on a static wall in real pymunk: the normal force comes
from the contact impulses, it sticks only above the threshold held for the dwell time, holds
against a pull below the hold force and comes off above it, and the failure draw is seeded."""

from __future__ import annotations

import pymunk
import pytest

from missionlang.sim.adhesion import AdhesionConfig, AdhesivePayload

DT_S = 0.001
SIZE_M = 0.04
THRESHOLD_N = 5.0
DWELL_S = 0.2
HOLD_N = 10.0


def _scene(probability: float = 0.0, seed: int = 0, gravity: float = 0.0
           ) -> tuple[pymunk.Space, pymunk.Body, AdhesivePayload]:
    """A vertical wall at x = 0 and a 100 g payload cube just touching it from +x."""
    space = pymunk.Space()
    space.gravity = (0.0, gravity)
    space.collision_slop = 0.0005  # metres, not pymunk's pixel-sized default
    wall = pymunk.Segment(space.static_body, (0.0, -1.0), (0.0, 1.0), 0.0)
    wall.friction = 0.8
    space.add(wall)
    body = pymunk.Body(0.1, pymunk.moment_for_box(0.1, (SIZE_M, SIZE_M)))
    body.position = (SIZE_M / 2 + 0.0002, 0.0)
    shape = pymunk.Poly.create_box(body, (SIZE_M, SIZE_M))
    shape.friction = 0.8
    space.add(body, shape)
    config = AdhesionConfig(force_threshold_n=THRESHOLD_N, dwell_time_s=DWELL_S,
                            hold_force_n=HOLD_N, failure_probability=probability)
    return space, body, AdhesivePayload(space, shape, wall, config, seed=seed)


def _push(space: pymunk.Space, body: pymunk.Body, payload: AdhesivePayload, force_x_n: float,
          seconds: float) -> None:
    """Apply a force along x (negative: into the wall) through the centre for ``seconds``."""
    for _ in range(round(seconds / DT_S)):
        body.apply_force_at_world_point((force_x_n, 0.0), body.position)
        space.step(DT_S)
        payload.update()


def test_normal_force_is_measured_from_the_contact() -> None:
    space, body, payload = _scene()
    _push(space, body, payload, -7.0, 0.05)
    assert payload.normal_force_n == pytest.approx(7.0, rel=0.01)
    _push(space, body, payload, 0.0, 0.05)
    assert payload.normal_force_n == pytest.approx(0.0, abs=1e-6)


def test_sticks_above_the_threshold_after_the_dwell() -> None:
    space, body, payload = _scene()
    _push(space, body, payload, -8.0, DWELL_S - 0.05)
    assert not payload.stuck  # not yet
    _push(space, body, payload, -8.0, 0.1)
    assert payload.stuck and payload.attempts == 1


def test_no_adhesion_below_the_threshold() -> None:
    space, body, payload = _scene()
    _push(space, body, payload, -(THRESHOLD_N - 0.5), 2.0)
    assert not payload.stuck and payload.attempts == 0
    _push(space, body, payload, 1.0, 0.3)
    assert body.position.x > SIZE_M / 2 + 0.01  # nothing holds it


def test_no_adhesion_when_the_press_is_too_short_or_broken() -> None:
    space, body, payload = _scene()
    for _ in range(3):  # three presses of 0.12 s each, with a lighter touch between
        _push(space, body, payload, -8.0, 0.12)
        _push(space, body, payload, -2.0, 0.05)
    assert not payload.stuck and payload.attempts == 0
    _push(space, body, payload, 1.0, 0.3)
    assert body.position.x > SIZE_M / 2 + 0.01


def test_holds_below_the_hold_force_and_comes_off_above() -> None:
    space, body, payload = _scene()
    _push(space, body, payload, -8.0, DWELL_S + 0.05)
    assert payload.stuck
    x_stuck = body.position.x
    _push(space, body, payload, 0.8 * HOLD_N, 0.5)
    assert payload.stuck and not payload.broken
    assert body.position.x - x_stuck < 1e-3
    _push(space, body, payload, 1.5 * HOLD_N, 0.2)
    assert not payload.stuck and payload.broken
    assert body.position.x - x_stuck > 0.05 and body.velocity.x > 0.0


def test_holds_its_weight_on_the_wall() -> None:
    space, body, payload = _scene(gravity=-9.81)
    _push(space, body, payload, -8.0, DWELL_S + 0.05)
    assert payload.stuck
    z_stuck = body.position.y
    _push(space, body, payload, 0.0, 1.0)  # let go: only gravity (≈ 1 N) pulls
    assert payload.stuck and abs(body.position.y - z_stuck) < 1e-3


def test_detach_on_command() -> None:
    space, body, payload = _scene()
    _push(space, body, payload, -8.0, DWELL_S + 0.05)
    assert payload.detach() and not payload.stuck and not payload.detach()
    _push(space, body, payload, -8.0, DWELL_S + 0.05)
    assert not payload.stuck  # the same press does not stick it again
    _push(space, body, payload, 1.0, 0.3)
    assert body.position.x > SIZE_M / 2 + 0.01


def _outcomes(probability: float, seed: int, presses: int) -> list[bool]:
    space, body, payload = _scene(probability, seed)
    outcomes = []
    for _ in range(presses):
        _push(space, body, payload, -8.0, DWELL_S + 0.02)
        outcomes.append(payload.stuck)
        payload.detach()
        _push(space, body, payload, 0.0, 0.01)  # the force drops: the next press is new
    assert payload.attempts == presses
    return outcomes


def test_failure_probability_and_seed() -> None:
    assert _outcomes(1.0, 0, 3) == [False] * 3
    assert _outcomes(0.0, 0, 3) == [True] * 3
    first = _outcomes(0.5, 5, 10)
    assert first == _outcomes(0.5, 5, 10)
    assert True in first and False in first
    assert len({tuple(_outcomes(0.5, seed, 10)) for seed in range(4)}) > 1


@pytest.mark.parametrize("kwargs", [
    {"force_threshold_n": 0.0}, {"dwell_time_s": -1.0}, {"hold_force_n": float("inf")},
    {"failure_probability": 1.2},
])
def test_config_rejects_bad_values(kwargs: dict[str, float]) -> None:
    with pytest.raises(ValueError):
        AdhesionConfig(**kwargs)
