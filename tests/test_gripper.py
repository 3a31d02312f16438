"""The magnetic gripper (sim/gripper.py) in real pymunk scenes: it attaches only within the
lateral tolerance and only on a mating plate, the switch is momentary, release pushes the
package away, the failure probability and the seed behave, an attached package changes the
carrier's dynamics, and the arm's end effector can pick a package up."""

from __future__ import annotations

import numpy as np
import pymunk
import pytest

from missionlang.control.arm import CartesianArmController
from missionlang.sim.arm_body import ArmBody
from missionlang.sim.gripper import GripperConfig, MagneticGripper, MatingPlate

DT_S = 0.001
PKG_SIZE_M = (0.10, 0.08)
PLATE_WIDTH_M = 0.06
PAD_RADIUS_M = 0.015
# pymunk's default slop (0.1) is meant for pixels; in metres it lets contacts sink 10 cm.
COLLISION_SLOP_M = 0.0005


class Scene:
    """A floor, a 150 g package on it with a plate on top, and a kinematic probe carrying the
    gripper's pad, starting ``height_m`` above the plate at lateral offset ``offset_m``."""

    def __init__(self, offset_m: float, config: GripperConfig | None = None, seed: int = 0,
                 height_m: float = 0.01, gravity: float = -9.81) -> None:
        self.space = pymunk.Space()
        self.space.gravity = (0.0, gravity)
        self.space.collision_slop = COLLISION_SLOP_M
        floor = pymunk.Segment(self.space.static_body, (-2.0, 0.0), (2.0, 0.0), 0.0)
        floor.friction = 0.8
        self.space.add(floor)
        self.package = pymunk.Body(0.15, pymunk.moment_for_box(0.15, PKG_SIZE_M))
        self.package.position = (0.0, PKG_SIZE_M[1] / 2)
        box = pymunk.Poly.create_box(self.package, PKG_SIZE_M)
        box.friction = 0.8
        self.space.add(self.package, box)
        self.probe = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        self.probe.position = (offset_m, PKG_SIZE_M[1] + PAD_RADIUS_M + height_m)
        self.space.add(self.probe)
        self.gripper = MagneticGripper(self.space, self.probe, (0.0, 0.0), config, seed=seed)
        self.gripper.add_plate(MatingPlate.on_top(self.package, PKG_SIZE_M[1], PLATE_WIDTH_M))
        self.switch: list[bool] = []

    def run(self, seconds: float, velocity: tuple[float, float] = (0.0, 0.0)) -> None:
        self.probe.velocity = velocity
        for _ in range(round(seconds / DT_S)):
            self.space.step(DT_S)
            self.gripper.update()
            self.switch.append(self.gripper.switch_pressed)

    def land(self) -> None:
        """Come down onto the plate at 0.1 m/s, press for 50 ms, then stop."""
        start = self.probe.position.y
        self.run((start - (PKG_SIZE_M[1] + PAD_RADIUS_M)) / 0.1 + 0.05, (0.0, -0.1))
        self.run(0.05)

    def lift(self, seconds: float = 0.3) -> None:
        self.run(seconds, (0.0, 0.2))


@pytest.mark.parametrize("offset_m", [0.0, 0.01, -0.019])
def test_attaches_within_the_tolerance(offset_m: float) -> None:
    scene = Scene(offset_m)
    scene.land()
    assert scene.gripper.attached and scene.gripper.attached_body is scene.package
    scene.lift()
    assert scene.package.position.y > PKG_SIZE_M[1] / 2 + 0.05  # carried off the floor


@pytest.mark.parametrize("offset_m", [0.022, -0.028])
def test_does_not_attach_outside_the_tolerance(offset_m: float) -> None:
    scene = Scene(offset_m)
    scene.land()
    assert scene.gripper.switch_pressed  # on the plate, so the switch closes...
    assert not scene.gripper.attached  # ...but too far from its centre to mate
    assert scene.gripper.attach_attempts == 0


def test_the_tolerance_is_configurable_up_to_3_cm() -> None:
    scene = Scene(0.025, GripperConfig(tolerance_m=0.03))
    scene.land()
    assert scene.gripper.attached
    with pytest.raises(ValueError):
        GripperConfig(tolerance_m=0.031)


def test_no_attach_on_the_side_without_a_plate() -> None:
    scene = Scene(0.0)
    # Start level with the package's side, 1 cm off it, and press into the side.
    scene.probe.position = (PKG_SIZE_M[0] / 2 + PAD_RADIUS_M + 0.01, PKG_SIZE_M[1] / 2)
    scene.run(0.3, (-0.1, 0.0))
    assert scene.package.velocity.x < 0.0 or scene.package.position.x < 0.0  # pushed it
    assert not scene.gripper.attached
    assert not any(scene.switch)


def test_no_attach_off_the_plate_on_the_top_face() -> None:
    scene = Scene(0.042)  # on the package's top, beyond the 6 cm plate's edge
    scene.land()
    assert not scene.gripper.switch_pressed and not scene.gripper.attached


def test_switch_is_true_only_while_pressed() -> None:
    scene = Scene(0.0, GripperConfig(attach_failure_probability=1.0), height_m=0.02)
    scene.run(0.05, (0.0, -0.1))
    assert not any(scene.switch)  # still 1.5 cm above the plate
    scene.land()
    assert scene.gripper.switch_pressed
    scene.lift()
    assert not scene.gripper.switch_pressed
    # one contiguous stretch of True: closed while on the plate, open before and after
    changes = sum(1 for a, b in zip(scene.switch[:-1], scene.switch[1:], strict=True) if a != b)
    assert changes == 2


def test_release_pushes_the_package_away() -> None:
    scene = Scene(0.0)
    scene.land()
    scene.lift(0.5)
    scene.run(0.2)  # hold it still in the air
    assert scene.gripper.attached
    assert scene.gripper.release()
    assert not scene.gripper.attached and not scene.gripper.release()
    away = scene.package.position - scene.probe.position
    relative = scene.package.velocity - scene.probe.velocity
    assert relative.dot(away.normalized()) > 0.25  # ≈ 0.05 N·s / 0.15 kg
    scene.run(0.05)
    assert not scene.gripper.attached  # no re-attach right after the flip
    assert (scene.package.position - scene.probe.position).length > away.length + 0.01


def test_release_on_the_table_then_a_new_landing_attaches_again() -> None:
    scene = Scene(0.0)
    scene.land()
    scene.gripper.release()
    scene.run(0.05)
    assert not scene.gripper.attached
    scene.lift(0.2)
    scene.land()
    assert scene.gripper.attached


def _outcomes(probability: float, seed: int, landings: int) -> list[bool]:
    scene = Scene(0.0, GripperConfig(attach_failure_probability=probability), seed=seed)
    outcomes = []
    for _ in range(landings):
        scene.land()
        outcomes.append(scene.gripper.attached)
        scene.gripper.release()
        scene.run(0.3)  # let the package settle back on the floor
        scene.lift(0.15)
    return outcomes


def test_failure_probability_one_never_attaches_zero_always_does() -> None:
    assert _outcomes(1.0, 3, 4) == [False] * 4
    assert _outcomes(0.0, 3, 4) == [True] * 4


def test_failures_are_deterministic_per_seed() -> None:
    first = _outcomes(0.5, 11, 8)
    assert first == _outcomes(0.5, 11, 8)
    assert True in first and False in first
    seeds = {tuple(_outcomes(0.5, seed, 8)) for seed in range(4)}
    assert len(seeds) > 1


def test_an_attached_package_changes_the_carriers_dynamics() -> None:
    def velocity_gain(attach: bool) -> float:
        space = pymunk.Space()  # no gravity: a free carrier and a free package
        space.collision_slop = COLLISION_SLOP_M
        carrier = pymunk.Body(1.0, 0.01)
        carrier.position = (0.0, PKG_SIZE_M[1] + PAD_RADIUS_M + 0.001)
        space.add(carrier)
        package = pymunk.Body(0.15, pymunk.moment_for_box(0.15, PKG_SIZE_M))
        space.add(package, pymunk.Poly.create_box(package, PKG_SIZE_M))
        package.position = (0.0, PKG_SIZE_M[1] / 2)
        gripper = MagneticGripper(space, carrier, (0.0, 0.0))
        if attach:
            gripper.add_plate(MatingPlate.on_top(package, PKG_SIZE_M[1], PLATE_WIDTH_M))
        carrier.velocity = (0.0, -0.05)  # drift onto the plate
        for _ in range(100):
            space.step(DT_S)
            gripper.update()
        assert gripper.attached == attach
        v0 = carrier.velocity.x
        for _ in range(100):  # push sideways with 1 N for 0.1 s
            carrier.apply_force_at_local_point((1.0, 0.0), (0.0, 0.0))
            space.step(DT_S)
            gripper.update()
        return carrier.velocity.x - v0

    assert velocity_gain(False) == pytest.approx(0.1, rel=0.02)  # F t / m
    assert velocity_gain(True) < 0.1 / 1.1  # the package's mass (and inertia) come along


def test_the_arm_picks_up_a_package() -> None:
    space = pymunk.Space()
    space.gravity = (0.0, -9.81)
    space.collision_slop = COLLISION_SLOP_M
    floor = pymunk.Segment(space.static_body, (-2.0, 0.0), (2.0, 0.0), 0.0)
    floor.friction = 0.8
    space.add(floor)
    package = pymunk.Body(0.15, pymunk.moment_for_box(0.15, PKG_SIZE_M))
    package.position = (0.3, PKG_SIZE_M[1] / 2)
    space.add(package, pymunk.Poly.create_box(package, PKG_SIZE_M))
    vehicle = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
    vehicle.position = (0.0, 0.6)
    space.add(vehicle, pymunk.Poly.create_box(vehicle, (0.65, 0.15)))
    arm = ArmBody(space, vehicle, initial_joint_angles_rad=(0.6, -0.8))
    gripper = MagneticGripper(space, arm.end_effector_body, arm.end_effector_local_m)
    gripper.add_plate(MatingPlate.on_top(package, PKG_SIZE_M[1], PLATE_WIDTH_M))
    controller = CartesianArmController()
    # Arm frame: x points down from the shoulder at z 0.5, y points to +x in the world.
    plate_top_z = PKG_SIZE_M[1] + PAD_RADIUS_M
    above = np.array([0.5 - plate_top_z - 0.05, 0.3])
    press = np.array([0.5 - plate_top_z + 0.005, 0.3])
    lifted = np.array([0.25, 0.3])
    target = above
    for step in range(8000):
        if step % 20 == 0:
            command = controller.update(step * DT_S, arm.joint_angles_rad(), target)
            arm.set_joint_velocity(command.joint_velocity_rad_s)
            if target is above and command.converged:
                target = press
            if gripper.attached:
                target = lifted
        space.step(DT_S)
        gripper.update()
    assert gripper.attached and gripper.attach_attempts == 1
    assert package.position.y > PKG_SIZE_M[1] / 2 + 0.15
    tip = arm.end_effector_world_m()
    assert tip == pytest.approx((0.3, 0.25), abs=0.01)  # at the lifted target


def _twisted(torque_n_m: float, config: GripperConfig | None) -> tuple[float, bool]:
    """Lift a package, then twist it with ``torque_n_m`` for 0.2 s: how far it turned (rad)
    relative to the pad (the probe does not turn), and whether it is still attached."""
    scene = Scene(0.0, config)
    scene.land()
    scene.lift(0.5)
    scene.run(0.2)
    assert scene.gripper.attached
    start = scene.package.angle
    for _ in range(round(0.2 / DT_S)):
        scene.package.torque = torque_n_m
        scene.space.step(DT_S)
        scene.gripper.update()
    return abs(scene.package.angle - start), scene.gripper.attached


def test_the_magnets_hold_moment_lets_the_plate_turn_only_beyond_it() -> None:
    limited = GripperConfig(hold_moment_n_m=0.02)
    assert _twisted(0.05, None)[0] < 1e-3  # rigid by default
    assert _twisted(0.01, limited)[0] < 1e-3  # below the hold moment: held
    turned, attached = _twisted(0.05, limited)
    assert turned > 0.1  # beyond it: the plate turns on the pad
    assert attached  # turning on the pad is not letting go


def test_config_and_plate_validation() -> None:
    with pytest.raises(ValueError):
        GripperConfig(hold_moment_n_m=0.0)
    with pytest.raises(ValueError):
        GripperConfig(attach_failure_probability=1.5)
    with pytest.raises(ValueError):
        GripperConfig(pad_radius_m=0.0)
    with pytest.raises(ValueError):
        MatingPlate(pymunk.Body(1.0, 1.0), (0.0, 0.0), 0.0)


def _pressed_exact(gripper: MagneticGripper) -> tuple[MatingPlate, float] | None:
    """The pressed test without the early out or the resting cache: every plate's frame."""
    tip = gripper.body.local_to_world(gripper.tip_local_m)
    slop = gripper.config.contact_slop_m
    reach = gripper.config.pad_radius_m + slop
    for plate in gripper.plates:
        along, across = plate.offsets_m(tip)
        if abs(along) <= plate.width_m / 2 and -slop <= across <= reach:
            return plate, along
    return None


def test_early_out_and_resting_cache_agree_with_the_exact_test() -> None:
    """Probe positions all around and on the plates of a resting (asleep) and a moving
    package: the fast path answers as the plain per-plate test, also after a sleeping
    package is moved by hand (which wakes it) and falls asleep again elsewhere."""
    space = pymunk.Space()
    space.gravity = (0.0, -9.81)
    space.collision_slop = COLLISION_SLOP_M
    space.sleep_time_threshold = 0.1
    floor = pymunk.Segment(space.static_body, (-2.0, 0.0), (2.0, 0.0), 0.0)
    floor.friction = 0.8
    space.add(floor)
    probe = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
    space.add(probe)
    gripper = MagneticGripper(space, probe, (0.0, 0.0), GripperConfig(
        attach_failure_probability=1.0))  # never attaches: only the switch is compared
    packages = []
    for x in (-0.3, 0.3):
        body = pymunk.Body(0.15, pymunk.moment_for_box(0.15, PKG_SIZE_M))
        body.position = (x, PKG_SIZE_M[1] / 2)
        box = pymunk.Poly.create_box(body, PKG_SIZE_M)
        box.friction = 0.8
        space.add(body, box)
        gripper.add_plate(MatingPlate.on_top(body, PKG_SIZE_M[1], PLATE_WIDTH_M))
        packages.append(body)
    probe.position = (0.0, 1.0)
    for _ in range(400):
        space.step(DT_S)
        gripper.update()
    assert all(b.is_sleeping for b in packages)
    rng = np.random.default_rng(3)
    top = PKG_SIZE_M[1] + PAD_RADIUS_M
    pressed = 0

    def probe_around(x0: float) -> None:
        nonlocal pressed
        for _ in range(300):
            probe.position = (x0 + float(rng.uniform(-0.06, 0.06)),
                              top + float(rng.uniform(-0.004, 0.006)))
            space.reindex_shapes_for_body(probe)
            fast, exact = gripper._pressed_on(), _pressed_exact(gripper)
            assert (fast is None) == (exact is None)
            if fast is not None and exact is not None:
                assert fast[0] is exact[0] and fast[1] == exact[1]
                pressed += 1

    for body in packages:
        probe_around(body.position.x)
    packages[1].position = (0.8, PKG_SIZE_M[1] / 2)  # moved by hand: pymunk wakes it
    assert not packages[1].is_sleeping
    probe.position = (0.0, 1.0)
    for _ in range(400):
        space.step(DT_S)
        gripper.update()
    assert packages[1].is_sleeping  # asleep again, at its new place
    probe_around(0.8)
    probe_around(0.3)  # where it was: nothing to press on any more
    assert pressed > 100
