"""The simulated camera: rendered and analytic modes agree, field of view, occlusion, drop-outs,
determinism, and a rendered frame written to PNG."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from missionlang.control.visual_servo import marker_in_vehicle_frame
from missionlang.sim.camera import (
    AnalyticCamera,
    AnalyticNoise,
    Marker,
    MarkerDetection,
    PinholeIntrinsics,
    Rectangle,
    RenderedCamera,
    look_at,
)

INTR = PinholeIntrinsics.from_fov(640, 480, math.radians(60.0))
EXACT = AnalyticNoise(position_noise_m=0.0, orientation_noise_rad=0.0)


def wall_pose(position_m: list[float], yaw_rad: float = 0.0) -> np.ndarray:
    """A pose on a wall facing -y (towards a camera at y < 0) turned by ``yaw_rad`` about z:
    K's z out of the face, K's y up the wall (world z)."""
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)
    z = np.array([-s, -c, 0.0])
    y = np.array([0.0, 0.0, 1.0])
    pose = np.eye(4)
    pose[:3, :3] = np.column_stack([np.cross(y, z), y, z])
    pose[:3, 3] = position_m
    return pose


def truth(marker: Marker, camera_pose: np.ndarray) -> np.ndarray:
    return np.linalg.inv(camera_pose) @ marker.pose


# (marker id, side m, camera distance m, marker yaw rad, lateral offset m)
SCENES = [
    (0, 0.10, 0.5, 0.0, 0.0),
    (7, 0.10, 1.0, 0.7, 0.15),
    (12, 0.15, 1.0, 0.4, -0.1),
    (23, 0.15, 1.5, -0.3, 0.2),
    (31, 0.20, 1.5, 0.2, 0.3),
    (49, 0.20, 2.0, -0.5, -0.3),
]


@pytest.mark.parametrize(("marker_id", "side_m", "distance_m", "yaw_rad", "offset_m"), SCENES)
def test_rendered_and_analytic_agree_within_1cm(marker_id: int, side_m: float,
                                                distance_m: float, yaw_rad: float,
                                                offset_m: float) -> None:
    marker = Marker(marker_id, side_m, wall_pose([offset_m, 0.0, 1.0 + offset_m / 2], yaw_rad))
    camera_pose = look_at([0.0, -distance_m, 1.0], [0.0, 0.0, 1.0])
    rendered = RenderedCamera(INTR, seed=3).detect(0.5, [marker], camera_pose)
    exact = AnalyticCamera(INTR, seed=3, noise=EXACT).detect(0.5, [marker], camera_pose)
    noisy = AnalyticCamera(INTR, seed=3).detect(0.5, [marker], camera_pose)
    assert [d.marker_id for d in rendered] == [marker_id]
    assert [d.marker_id for d in exact] == [marker_id]
    assert [d.marker_id for d in noisy] == [marker_id]
    true_t = truth(marker, camera_pose)
    np.testing.assert_allclose(exact[0].transform_c_k, true_t, atol=1e-12)
    assert np.linalg.norm(rendered[0].translation_c_k_m - exact[0].translation_c_k_m) < 0.01
    assert np.linalg.norm(rendered[0].translation_c_k_m - noisy[0].translation_c_k_m) < 0.01
    # same orientation (a few degrees), same corners (about a pixel)
    relative = rendered[0].rotation_c_k.T @ exact[0].rotation_c_k
    angle = math.acos(max(-1.0, min(1.0, (np.trace(relative) - 1.0) / 2.0)))
    assert angle < math.radians(5.0)
    np.testing.assert_allclose(rendered[0].corners_px, exact[0].corners_px, atol=1.5)


def test_several_markers_ids_and_frame_chain() -> None:
    markers = [Marker(i, 0.15, wall_pose([x, 0.0, 1.0])) for i, x in
               ((4, -0.4), (9, 0.0), (2, 0.4))]
    camera_pose = look_at([0.0, -1.2, 1.0], [0.0, 0.0, 1.0])
    rendered = RenderedCamera(INTR).detect(0.0, markers, camera_pose)
    analytic = AnalyticCamera(INTR).detect(0.0, markers, camera_pose)
    assert [d.marker_id for d in rendered] == [2, 4, 9]
    assert [d.marker_id for d in analytic] == [2, 4, 9]
    for r, a in zip(rendered, analytic, strict=True):
        assert np.linalg.norm(r.translation_c_k_m - a.translation_c_k_m) < 0.01
    # the visual servo's chain: a level forward camera (its FORWARD_CAMERA mounting) 1.2 m in
    # front of marker 9 sees it 1.2 m ahead, facing back at the vehicle (yaw pi/2 with the
    # world-aligned vehicle frame looking along +y)
    marker_9 = marker_in_vehicle_frame(rendered[2].transform_c_k, 0.0, 0.0, math.pi / 2)
    assert marker_9.x_m == pytest.approx(0.0, abs=0.01)
    assert marker_9.y_m == pytest.approx(1.2, abs=0.01)
    assert marker_9.z_m == pytest.approx(0.0, abs=0.01)


@pytest.mark.parametrize("camera", ["analytic", "rendered"])
def test_outside_fov_or_behind_is_not_detected(camera: str) -> None:
    cam = RenderedCamera(INTR) if camera == "rendered" else AnalyticCamera(INTR)
    marker = Marker(5, 0.15, wall_pose([0.0, 0.0, 1.0]))
    ahead = look_at([0.0, -1.0, 1.0], [0.0, 0.0, 1.0])
    assert [d.marker_id for d in cam.detect(0.0, [marker], ahead)] == [5]
    aside = look_at([0.0, -1.0, 1.0], [-5.0, 0.0, 1.0])  # marker 79 deg off the axis
    assert cam.detect(0.0, [marker], aside) == []
    away = look_at([0.0, -1.0, 1.0], [0.0, -2.0, 1.0])  # marker behind the camera
    assert cam.detect(0.0, [marker], away) == []
    behind_wall = look_at([0.0, 1.0, 1.0], [0.0, 0.0, 1.0])  # sees the back of the sheet
    assert cam.detect(0.0, [marker], behind_wall) == []


def test_analytic_range_and_size_limits() -> None:
    marker = Marker(5, 0.10, wall_pose([0.0, 0.0, 1.0]))
    near = AnalyticCamera(INTR, noise=AnalyticNoise(max_range_m=1.5))
    assert near.detect(0.0, [marker], look_at([0.0, -1.4, 1.0], [0.0, 0.0, 1.0]))
    assert near.detect(0.0, [marker], look_at([0.0, -1.6, 1.0], [0.0, 0.0, 1.0])) == []
    small = AnalyticCamera(INTR, noise=AnalyticNoise(min_side_px=60.0))  # it is 55 px
    assert small.detect(0.0, [marker], look_at([0.0, -1.0, 1.0], [0.0, 0.0, 1.0])) == []


@pytest.mark.parametrize("camera", ["analytic", "rendered"])
def test_occlusion_by_a_rectangle_and_by_another_marker(camera: str) -> None:
    marker = Marker(5, 0.15, wall_pose([0.0, 0.0, 1.0]))
    wall = Rectangle(wall_pose([0.0, 0.001, 1.0]), 2.0, 2.0)  # the marker is printed on it
    board = Rectangle(wall_pose([0.0, -0.5, 1.0]), 0.4, 0.4)  # between camera and marker
    camera_pose = look_at([0.0, -1.0, 1.0], [0.0, 0.0, 1.0])

    def make(occluders: list[Rectangle]) -> AnalyticCamera | RenderedCamera:
        if camera == "rendered":
            return RenderedCamera(INTR, occluders=occluders)
        return AnalyticCamera(INTR, occluders=occluders)

    assert [d.marker_id for d in make([wall]).detect(0.0, [marker], camera_pose)] == [5]
    assert make([wall, board]).detect(0.0, [marker], camera_pose) == []
    front = Marker(6, 0.2, wall_pose([0.0, -0.3, 1.0]))
    seen = make([wall]).detect(0.0, [marker, front], camera_pose)
    assert [d.marker_id for d in seen] == [6]


def test_dropout_probability_extremes() -> None:
    markers = [Marker(i, 0.15, wall_pose([x, 0.0, 1.0])) for i, x in
               ((1, -0.3), (2, 0.0), (3, 0.3))]
    camera_pose = look_at([0.0, -1.2, 1.0], [0.0, 0.0, 1.0])
    never = AnalyticCamera(INTR, noise=AnalyticNoise(dropout_probability=1.0))
    always = AnalyticCamera(INTR, noise=AnalyticNoise(dropout_probability=0.0))
    half = AnalyticCamera(INTR, noise=AnalyticNoise(dropout_probability=0.5))
    times = [k * 0.01 for k in range(200)]
    assert all(never.detect(t, markers, camera_pose) == [] for t in times)
    assert all(len(always.detect(t, markers, camera_pose)) == 3 for t in times)
    seen = sum(len(half.detect(t, markers, camera_pose)) for t in times)
    assert 0.4 * 600 < seen < 0.6 * 600


def test_analytic_noise_has_the_configured_spread() -> None:
    marker = Marker(1, 0.15, wall_pose([0.0, 0.0, 1.0]))
    camera_pose = look_at([0.0, -1.0, 1.0], [0.0, 0.0, 1.0])
    cam = AnalyticCamera(INTR, seed=11, noise=AnalyticNoise(position_noise_m=0.004))
    errors = np.array([cam.detect(k * 0.01, [marker], camera_pose)[0].translation_c_k_m
                       for k in range(400)]) - truth(marker, camera_pose)[:3, 3]
    np.testing.assert_allclose(errors.std(axis=0), 0.004, rtol=0.15)
    np.testing.assert_allclose(errors.mean(axis=0), 0.0, atol=0.001)


@pytest.mark.parametrize("camera", ["analytic", "rendered"])
def test_deterministic_per_seed_and_time(camera: str) -> None:
    markers = [Marker(3, 0.15, wall_pose([0.1, 0.0, 1.0], 0.3)),
               Marker(8, 0.1, wall_pose([-0.2, 0.0, 1.1]))]
    camera_pose = look_at([0.05, -1.1, 1.02], [0.0, 0.0, 1.0])

    def run(seed: int, t_s: float) -> list[np.ndarray]:
        cam = RenderedCamera(INTR, seed=seed) if camera == "rendered" else \
            AnalyticCamera(INTR, seed=seed)
        cam.detect(0.123, markers, camera_pose)  # history does not matter
        return [np.concatenate([d.rotation_c_k.ravel(), d.translation_c_k_m, d.corners_px.ravel()])
                for d in cam.detect(t_s, markers, camera_pose)]

    first, again, other_seed = run(1, 0.5), run(1, 0.5), run(2, 0.5)
    assert len(first) == 2
    for a, b in zip(first, again, strict=True):
        assert np.array_equal(a, b)
    assert any(not np.array_equal(a, b) for a, b in zip(first, other_seed, strict=True))
    if camera == "rendered":
        cam = RenderedCamera(INTR, seed=1)
        assert np.array_equal(cam.render(0.5, markers, camera_pose),
                              RenderedCamera(INTR, seed=1).render(0.5, markers, camera_pose))
        assert not np.array_equal(cam.render(0.5, markers, camera_pose),
                                  cam.render(0.6, markers, camera_pose))


def test_rendered_frame_writes_to_png(tmp_path: Path) -> None:
    import cv2

    marker = Marker(7, 0.15, wall_pose([0.1, 0.0, 1.1]))
    wall = Rectangle(wall_pose([0.0, 0.001, 1.0]), 1.2, 0.8)  # the marker is printed on it
    camera_pose = look_at([-0.5, -0.7, 1.0], [0.0, 0.0, 1.0])  # from the left, obliquely
    cam = RenderedCamera(INTR, seed=0, occluders=[wall])
    image = cam.render(0.0, [marker], camera_pose)
    assert image.shape == (480, 640) and image.dtype == np.uint8
    for path in (tmp_path / "frame.png", Path("/tmp/camera_frame.png")):
        assert cv2.imwrite(str(path), image)
    back = cv2.imread(str(tmp_path / "frame.png"), cv2.IMREAD_GRAYSCALE)
    assert np.array_equal(back, image)
    assert [d.marker_id for d in cam.detect_image(back, [marker])] == [7]
    # in perspective: seen from the left, the marker's near (left) edge is the taller one
    corners = cam.detect_image(back, [marker])[0].corners_px
    left_px = corners[3, 1] - corners[0, 1]
    right_px = corners[2, 1] - corners[1, 1]
    assert left_px > 1.05 * right_px
    # the wall fills its part of the frame evenly (no blending inside it)
    assert abs(float(np.median(image[400:470, 20:200])) - cam.occluder_grey) <= 1.0


def test_validation() -> None:
    with pytest.raises(ValueError, match="unique"):
        AnalyticCamera(INTR).detect(0.0, [Marker(1, 0.1, np.eye(4)), Marker(1, 0.1, np.eye(4))],
                                    np.eye(4))
    with pytest.raises(ValueError, match="ids 0-49"):
        RenderedCamera(INTR).detect(0.0, [Marker(50, 0.1, np.eye(4))], np.eye(4))
    with pytest.raises(ValueError, match="rigid"):
        Marker(1, 0.1, 2.0 * np.eye(4))
    with pytest.raises(ValueError, match="t_s"):
        AnalyticCamera(INTR).detect(-1.0, [], np.eye(4))
    with pytest.raises(ValueError, match="dropout_probability"):
        AnalyticNoise(dropout_probability=1.5)
    with pytest.raises(ValueError, match="horizontal_fov_rad"):
        PinholeIntrinsics.from_fov(640, 480, math.pi)


def test_intrinsics_from_fov() -> None:
    assert INTR.fx_px == pytest.approx(320.0 / math.tan(math.radians(30.0)))
    assert (INTR.cx_px, INTR.cy_px) == (319.5, 239.5)
    assert INTR.project([[0.0, 0.0, 1.0]]).tolist() == [[319.5, 239.5]]


def test_module_imports_no_cv2_until_rendering() -> None:
    code = ("import sys\nimport missionlang.sim.camera, missionlang.sim.depth\n"
            "from missionlang.sim.camera import AnalyticCamera, PinholeIntrinsics\n"
            "AnalyticCamera(PinholeIntrinsics.from_fov(64, 48, 1.0)).detect(0.0, [], "
            "__import__('numpy').eye(4))\n"
            "print(sorted(m for m in ('cv2', 'pymunk', 'missionlang.interpreter') "
            "if m in sys.modules))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60, check=True).stdout
    assert out.strip() == "[]"


# ---------------------------------------------------------------------- fast paths

def _reference_detect(cam: AnalyticCamera, t_s: float, markers: list[Marker],
                      camera_pose: np.ndarray
                      ) -> tuple[list[tuple[int, np.ndarray, np.ndarray, np.ndarray]], set[int]]:
    """The analytic camera as first written, one marker and one sight line at a time: the
    specification its batched ``detect`` must reproduce bit for bit. Returns the detections
    and the ids that pass the noise-free visibility test."""
    cfg = cam.noise
    t_us = int(round(t_s * 1e6))
    t_c_w = np.eye(4)
    t_c_w[:3, :3] = camera_pose[:3, :3].T
    t_c_w[:3, 3] = -camera_pose[:3, :3].T @ camera_pose[:3, 3]

    def corners_k(side: float) -> np.ndarray:
        h = side / 2.0
        return np.array([[-h, h, 0.0], [h, h, 0.0], [h, -h, 0.0], [-h, -h, 0.0]])

    def hits(start: np.ndarray, end: np.ndarray, rect: Rectangle) -> float | None:
        normal = rect.pose[:3, 2]
        direction = end - start
        denom = float(normal @ direction)
        if abs(denom) < 1e-12:
            return None
        s = float(normal @ (rect.pose[:3, 3] - start)) / denom
        if not 0.0 < s < 1.0:
            return None
        local = rect.pose[:3, :3].T @ (start + s * direction - rect.pose[:3, 3])
        if abs(local[0]) > rect.width_m / 2.0 or abs(local[1]) > rect.height_m / 2.0:
            return None
        return s * float(np.linalg.norm(direction))

    def visible(marker: Marker) -> bool:
        t_c_k = t_c_w @ marker.pose
        distance = float(np.linalg.norm(t_c_k[:3, 3]))
        if not cfg.min_range_m <= distance <= cfg.max_range_m:
            return False
        corners_c = corners_k(marker.side_m) @ t_c_k[:3, :3].T + t_c_k[:3, 3]
        if np.any(corners_c[:, 2] <= 1e-6):
            return False
        pixels = cam.intrinsics.project(corners_c)
        if not cam.intrinsics.in_image(pixels):
            return False
        if np.min(np.linalg.norm(pixels - np.roll(pixels, 1, axis=0), axis=1)) \
                < cfg.min_side_px:
            return False
        if float(t_c_k[:3, 2] @ (-t_c_k[:3, 3] / distance)) < math.cos(cfg.max_view_angle_rad):
            return False
        eye = camera_pose[:3, 3]
        targets = np.vstack([marker.pose[:3, 3], corners_k(marker.side_m)
                             @ marker.pose[:3, :3].T + marker.pose[:3, 3]])
        blockers = list(cam.occluders) + [m.paper for m in markers if m is not marker]
        for target in targets:
            reach = float(np.linalg.norm(target - eye))
            for rect in blockers:
                hit = hits(eye, target, rect)
                if hit is not None and hit < reach - 1e-3:
                    return False
        return True

    out = []
    visible_ids = {m.marker_id for m in markers if visible(m)}
    for marker in sorted(markers, key=lambda m: m.marker_id):
        rng = np.random.default_rng(np.random.SeedSequence([cam.seed, t_us, marker.marker_id]))
        drop, position_draw, rotation_draw = (rng.random(), rng.standard_normal(3),
                                              rng.standard_normal(3))
        if marker.marker_id not in visible_ids or drop < cfg.dropout_probability:
            continue
        rotvec = cfg.orientation_noise_rad * rotation_draw
        angle = float(np.linalg.norm(rotvec))
        k = rotvec / angle
        kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
        noise = np.eye(3) + math.sin(angle) * kx + (1.0 - math.cos(angle)) * (kx @ kx)
        t_c_k = t_c_w @ marker.pose
        rotation = noise @ t_c_k[:3, :3]
        translation = t_c_k[:3, 3] + cfg.position_noise_m * position_draw
        corners = cam.intrinsics.project(corners_k(marker.side_m) @ rotation.T + translation)
        out.append((marker.marker_id, rotation, translation, corners))
    return out, visible_ids


def _random_scene(rng: np.random.Generator) -> tuple[list[Marker], list[Rectangle], np.ndarray]:
    """Markers on a wall-ish cloud in front of a camera, some turned away, some overlapping,
    and a few boards between: every visibility rule gets exercised."""
    markers = []
    for i in range(int(rng.integers(3, 9))):
        pose = wall_pose([float(rng.uniform(-0.6, 0.6)), float(rng.uniform(-0.6, 0.8)),
                          float(rng.uniform(0.5, 1.5))], float(rng.uniform(-1.6, 1.6)))
        markers.append(Marker(i, float(rng.uniform(0.03, 0.2)), pose))
    boards = [Rectangle(wall_pose([float(rng.uniform(-0.5, 0.5)), float(rng.uniform(-0.8, 0.0)),
                                   float(rng.uniform(0.6, 1.4))], float(rng.uniform(-0.5, 0.5))),
                        float(rng.uniform(0.05, 0.3)), float(rng.uniform(0.05, 0.3)))
              for _ in range(int(rng.integers(0, 3)))]
    eye = [float(rng.uniform(-0.3, 0.3)), float(rng.uniform(-2.5, -1.2)),
           float(rng.uniform(0.8, 1.2))]
    target = [float(rng.uniform(-0.3, 0.3)), 0.0, float(rng.uniform(0.8, 1.2))]
    return markers, boards, look_at(eye, target)


def test_batched_analytic_camera_matches_the_per_marker_reference_bit_for_bit() -> None:
    """Decisions, poses and corners exactly the reference's (the fast camera keeps numpy's
    products, and their roundings, wherever the reference has them)."""
    rng = np.random.default_rng(2024)
    compared = seen = 0
    for trial in range(150):
        markers, boards, camera_pose = _random_scene(rng)
        cam = AnalyticCamera(INTR, seed=trial, occluders=boards,
                             noise=AnalyticNoise(dropout_probability=0.1))
        t = trial * 0.1
        expected, visible_ids = _reference_detect(cam, t, markers, camera_pose)
        got = cam.detect(t, markers, camera_pose)
        assert [d.marker_id for d in got] == [e[0] for e in expected]
        for d, (_, rotation, translation, corners) in zip(got, expected, strict=True):
            assert np.array_equal(d.rotation_c_k, rotation)
            assert np.array_equal(d.translation_c_k_m, translation)
            assert np.array_equal(d.corners_px, corners)
        compared += len(markers)
        seen += len(got)
        for m in markers:  # the public one-marker test agrees with the batch
            assert cam.visible(m, markers, camera_pose) == (m.marker_id in visible_ids)
    assert 0.2 * compared < seen < 0.9 * compared  # both seen and hidden markers occurred


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0.0:
        q[:, 0] = -q[:, 0]
    return q


def _pose(rotation: np.ndarray, position: np.ndarray) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, :3] = rotation
    pose[:3, 3] = position
    return pose


def _hard_scene(rng: np.random.Generator) -> tuple[list[Marker], list[Rectangle], np.ndarray]:
    """Everything the fast paths shortcut: markers in any orientation all around the view
    (on the image border, near and behind the camera, through its plane), markers stacked
    along the lines of sight of others, large boards across the camera plane or behind it."""
    camera_pose = look_at(rng.uniform(-1.0, 1.0, 3), rng.uniform(-1.0, 1.0, 3) + [0.0, 3.0, 0.0])
    rotation, eye = camera_pose[:3, :3], camera_pose[:3, 3]
    fx, cx, cy = INTR.fx_px, INTR.cx_px, INTR.cy_px

    def ahead(u: float, v: float, depth: float) -> np.ndarray:  # a pixel's ray, in W
        return eye + rotation @ (depth * np.array([(u - cx) / fx, (v - cy) / fx, 1.0]))

    markers: list[Marker] = []
    for i in range(int(rng.integers(4, 12))):
        kind = rng.random()
        if kind < 0.35:  # anywhere in (or just outside) the image
            where = ahead(rng.uniform(-60, 700), rng.uniform(-60, 540), rng.uniform(0.2, 3.0))
        elif kind < 0.6:  # on the border
            u, v = [(rng.uniform(-3, 3), rng.uniform(0, 480)), (rng.uniform(637, 643),
                                                                rng.uniform(0, 480)),
                    (rng.uniform(0, 640), rng.uniform(-3, 3)),
                    (rng.uniform(0, 640), rng.uniform(477, 483))][int(rng.integers(4))]
            where = ahead(u, v, rng.uniform(0.3, 3.0))
        elif kind < 0.65:  # small, its centre within a few pixels of the border
            u, v = [(rng.uniform(-6, 6), rng.uniform(0, 480)), (rng.uniform(633, 646),
                                                                rng.uniform(0, 480)),
                    (rng.uniform(0, 640), rng.uniform(-6, 6)),
                    (rng.uniform(0, 640), rng.uniform(473, 486))][int(rng.integers(4))]
            depth = rng.uniform(0.5, 3.0)
            where = ahead(u, v, depth)
            rot = look_at(where, eye)[:3, :3]
            markers.append(Marker(i, float(depth * rng.uniform(5.0, 12.0) / fx),
                                  _pose(rot, where)))
            continue
        elif kind < 0.75 and markers:  # in front of, or behind, another marker
            other = markers[int(rng.integers(len(markers)))].pose[:3, 3]
            where = eye + (other - eye) * rng.uniform(0.3, 1.3)
        elif kind < 0.9:  # close to the camera, through its plane, behind it
            where = eye + rotation @ rng.uniform([-0.3, -0.3, -0.4], [0.3, 0.3, 0.3])
        else:
            where = eye + rng.normal(size=3)
        # mostly turned towards the camera (K's z towards it), so many pass the angle test
        rot = _random_rotation(rng)
        if rng.random() < 0.7:
            rot = look_at(where, eye + rng.normal(scale=0.3, size=3))[:3, :3]
        markers.append(Marker(i, float(rng.uniform(0.02, 0.3)), _pose(rot, where)))
    boards = []
    for _ in range(int(rng.integers(0, 4))):
        if rng.random() < 0.5:
            where = ahead(rng.uniform(0, 640), rng.uniform(0, 480), rng.uniform(0.1, 2.0))
        else:
            where = eye + rotation @ rng.uniform([-1.0, -1.0, -1.5], [1.0, 1.0, 0.5])
        boards.append(Rectangle(_pose(_random_rotation(rng), where),
                                float(rng.uniform(0.02, 2.0)), float(rng.uniform(0.02, 2.0))))
    return markers, boards, camera_pose


def test_fast_paths_match_the_reference_on_hard_scenes(monkeypatch: pytest.MonkeyPatch) -> None:
    """The occlusion pre-test, the quick centre test and the cached scene arrays change no
    decision and no bit of a detection, on scenes made to hit their edges; and the exact
    occlusion test does run (on the pairs the pre-test leaves it), on a part of the pairs."""
    calls = {"exact": 0, "kept": 0, "all": 0}
    occluded, pairs_of = AnalyticCamera._occluded, AnalyticCamera._occlusion_pairs

    def counting_occluded(self: AnalyticCamera, *args: object) -> object:
        calls["exact"] += 1
        return occluded(self, *args)  # type: ignore[arg-type]

    def counting_pairs(self: AnalyticCamera, sc: object, t_c_w: object,
                       candidates: list[int], *args: object) -> dict[int, list[int]]:
        pairs = pairs_of(self, sc, t_c_w, candidates, *args)  # type: ignore[arg-type]
        calls["kept"] += sum(len(g) for g in pairs.values())
        calls["all"] += len(candidates) * (len(self.occluders) + len(sc.markers) - 1)  # type: ignore[attr-defined]
        return pairs

    monkeypatch.setattr(AnalyticCamera, "_occluded", counting_occluded)
    monkeypatch.setattr(AnalyticCamera, "_occlusion_pairs", counting_pairs)
    rng = np.random.default_rng(77)
    visible_total = hidden_by_sheets = 0
    for trial in range(300):
        markers, boards, camera_pose = _hard_scene(rng)
        cam = AnalyticCamera(INTR, seed=trial, occluders=boards,
                             noise=AnalyticNoise(dropout_probability=0.1, min_side_px=4.0,
                                                 max_view_angle_rad=math.radians(85.0)))
        for step in range(2):  # the second frame runs on the cached scene
            t = trial * 0.1 + step * 0.05
            expected, visible_ids = _reference_detect(cam, t, markers, camera_pose)
            got = cam.detect(t, markers, camera_pose)
            assert [d.marker_id for d in got] == [e[0] for e in expected]
            for d, (_, rotation, translation, corners) in zip(got, expected, strict=True):
                assert np.array_equal(d.rotation_c_k, rotation)
                assert np.array_equal(d.translation_c_k_m, translation)
                assert np.array_equal(d.corners_px, corners)
        bare = AnalyticCamera(INTR, noise=cam.noise)  # no occluders, no sheets
        unoccluded = {m.marker_id for m in markers if bare.visible(m, [m], camera_pose)}
        hidden_by_sheets += len(unoccluded - visible_ids)
        visible_total += len(visible_ids)
        for m in markers:
            assert cam.visible(m, markers, camera_pose) == (m.marker_id in visible_ids)
    assert visible_total > 150 and hidden_by_sheets > 100  # seen ones, and hidden ones
    assert calls["exact"] > 30 and calls["kept"] < calls["all"] / 2


def test_decisions_on_their_thresholds_are_the_references() -> None:
    """Range, angle and size limits set to a marker's own distance, viewing angle cosine and
    shortest edge (as the reference computes them): the fast camera decides these ties, and
    the ulp either side of them, exactly as the reference does (the angle, on Python floats
    within 1e-15 of numpy's dot, goes to numpy's dot that close to its limit)."""
    rng = np.random.default_rng(9)
    ties = 0
    for trial in range(30):
        markers, _, camera_pose = _random_scene(rng)
        t_c_w = np.linalg.inv(camera_pose)
        for m in markers:
            t_c_k = t_c_w @ m.pose
            distance = float(np.linalg.norm(t_c_k[:3, 3]))
            cos_view = float(t_c_k[:3, 2] @ (-t_c_k[:3, 3] / distance))
            corners = INTR.project(m.corners_k @ t_c_k[:3, :3].T + t_c_k[:3, 3]) \
                if np.all((m.corners_k @ t_c_k[:3, :3].T + t_c_k[:3, 3])[:, 2] > 1e-6) else None
            limits = [AnalyticNoise(min_range_m=distance), AnalyticNoise(max_range_m=distance),
                      AnalyticNoise(min_range_m=np.nextafter(distance, 9.0)),
                      AnalyticNoise(max_range_m=np.nextafter(distance, 0.0))]
            if -1.0 < cos_view < 1.0:
                angle = math.acos(cos_view)
                limits += [AnalyticNoise(max_view_angle_rad=a) for a in (
                    angle, np.nextafter(angle, 0.0), np.nextafter(angle, 4.0))]
            if corners is not None:
                edge = float(np.min(np.linalg.norm(corners - np.roll(corners, 1, axis=0),
                                                   axis=1)))
                limits += [AnalyticNoise(min_side_px=edge),
                           AnalyticNoise(min_side_px=np.nextafter(edge, 1e9))]
            for noise in limits:
                cam = AnalyticCamera(INTR, seed=trial, noise=noise)
                expected, visible_ids = _reference_detect(cam, 0.2, markers, camera_pose)
                got = cam.detect(0.2, markers, camera_pose)
                assert [d.marker_id for d in got] == [e[0] for e in expected]
                for d, (_, rotation, translation, _) in zip(got, expected, strict=True):
                    assert np.array_equal(d.rotation_c_k, rotation)
                    assert np.array_equal(d.translation_c_k_m, translation)
                ties += 1
    assert ties > 700


def test_the_scene_cache_follows_the_markers() -> None:
    """The camera keeps a scene's arrays while its markers are the same objects: a marker
    replaced (a package that moved, a new Marker), the list reordered, grown or shrunk, or
    changed in place by the caller between frames, is seen as it is now; a marker's pose
    cannot be changed in place."""
    camera_pose = look_at([0.0, -1.2, 1.0], [0.0, 0.0, 1.0])
    markers = [Marker(i, 0.1, wall_pose([x, 0.0, 1.0])) for i, x in
               ((1, -0.3), (2, 0.0), (3, 0.3))]
    cam = AnalyticCamera(INTR, noise=EXACT)

    def same(frame: list[Marker]) -> None:
        got = cam.detect(0.5, frame, camera_pose)
        expected = AnalyticCamera(INTR, noise=EXACT).detect(0.5, list(frame), camera_pose)
        assert [d.marker_id for d in got] == [d.marker_id for d in expected]
        for a, b in zip(got, expected, strict=True):
            assert np.array_equal(a.transform_c_k, b.transform_c_k)

    same(markers)
    markers[1] = Marker(2, 0.1, wall_pose([0.05, 0.0, 1.1]))  # moved: the caller's own list
    same(markers)
    markers[0] = Marker(7, 0.1, wall_pose([-0.3, 0.0, 0.9]))  # another id
    same(markers)
    same(markers[::-1])
    same(markers[:2])
    same([*markers, Marker(4, 0.1, wall_pose([0.0, 0.0, 0.8]))])
    same([Marker(i, 0.1, wall_pose([0.1 * i - 0.3, 0.0, 1.0])) for i in range(6)])
    same([])
    hidden = Marker(9, 0.2, wall_pose([0.0, -0.4, 1.0]))  # in front of marker 2
    same([*markers, hidden])
    with pytest.raises(ValueError, match="unique"):
        cam.detect(0.5, [*markers, Marker(2, 0.1, np.eye(4))], camera_pose)
    with pytest.raises(ValueError, match="Marker objects"):
        cam.detect(0.5, [markers[0], "marker"], camera_pose)  # type: ignore[list-item]
    same(markers)  # a failed call leaves the cache as it was
    assert len(cam.detect(0.5, (m for m in markers), camera_pose)) == 3  # any iterable
    import copy
    import pickle

    for marker in (markers[0], pickle.loads(pickle.dumps(markers[0])), copy.deepcopy(markers[0]),
                   copy.copy(markers[0])):
        with pytest.raises(ValueError, match="read-only"):
            marker.pose[0, 3] = 1.0
        with pytest.raises(ValueError, match="read-only"):
            marker.paper.pose[0, 3] = 1.0


def test_one_camera_in_several_threads() -> None:
    """A camera called from several threads at once (each its own frames) detects in each
    what it detects alone: its reused generator is its making thread's, its scene cache is
    replaced, never changed in place; it pickles, caches and all."""
    import pickle
    import threading

    rng = np.random.default_rng(3)
    scenes = [_random_scene(rng) for _ in range(12)]
    cam = AnalyticCamera(INTR, seed=5, noise=AnalyticNoise(dropout_probability=0.2))

    def frames(k: int) -> list[tuple[float, list[Marker], np.ndarray]]:
        out = []
        for j in range(40):
            markers, _, pose = scenes[(k + j) % len(scenes)]
            if j % 3 == 1:  # a moved marker: a new object in the list
                markers = [Marker(markers[0].marker_id, markers[0].side_m,
                                  markers[0].pose + np.diag([0.0, 0.0, 0.0, 0.0])),
                           *markers[1:]]
            out.append((0.1 * (k * 100 + j), markers, pose))
        return out

    def run(camera: AnalyticCamera, work: list[tuple[float, list[Marker], np.ndarray]]
            ) -> list[list[np.ndarray]]:
        return [[np.concatenate([d.rotation_c_k.ravel(), d.translation_c_k_m,
                                 d.corners_px.ravel()]) for d in camera.detect(*frame)]
                for frame in work]

    work = [frames(k) for k in range(4)]
    alone = [run(AnalyticCamera(INTR, seed=5, noise=cam.noise), w) for w in work]
    results: dict[int, list[list[np.ndarray]]] = {}
    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    try:
        threads = [threading.Thread(target=lambda k=k: results.__setitem__(k, run(cam, work[k])))
                   for k in range(1, 4)]
        for thread in threads:
            thread.start()
        results[0] = run(cam, work[0])
        for thread in threads:
            thread.join()
    finally:
        sys.setswitchinterval(interval)
    for k in range(4):
        for got, expected in zip(results[k], alone[k], strict=True):
            assert len(got) == len(expected)
            assert all(np.array_equal(a, b) for a, b in zip(got, expected, strict=True))
    copy = pickle.loads(pickle.dumps(cam))
    assert all(np.array_equal(a, b) for a, b in zip(run(copy, work[0])[5], alone[0][5],
                                                      strict=True))


def test_markers_at_the_camera_plane_are_left_to_the_exact_test() -> None:
    """With no minimum range, a half-millimetre marker 0.8 mm ahead (its corners nearer the
    camera plane than the pre-test bounds images, so its pairs go to the exact test; nearer
    than the 1 mm depth tie, so nothing hides it) is decided as the reference decides."""
    camera_pose = look_at([0.0, -1.0, 1.0], [0.0, 0.0, 1.0])
    tiny = Marker(1, 0.0005, wall_pose([0.0, -0.9992, 1.0]))  # 0.8 mm ahead
    aside = Marker(2, 0.0005, wall_pose([0.0004, -0.9992, 1.0]))
    between = Rectangle(wall_pose([0.0, -0.9995, 1.0]), 0.0002, 0.0002)
    for occluders, markers in (([], [tiny]), ([between], [tiny]), ([between], [aside]),
                               ([], [tiny, aside])):
        cam = AnalyticCamera(INTR, occluders=occluders,
                             noise=AnalyticNoise(min_range_m=0.0, max_view_angle_rad=1.5))
        expected, _ = _reference_detect(cam, 0.0, markers, camera_pose)
        got = cam.detect(0.0, markers, camera_pose)
        assert [d.marker_id for d in got] == [e[0] for e in expected]
        for d, (_, rotation, translation, _) in zip(got, expected, strict=True):
            assert np.array_equal(d.rotation_c_k, rotation)
            assert np.array_equal(d.translation_c_k_m, translation)
    assert [d.marker_id for d in AnalyticCamera(
        INTR, noise=AnalyticNoise(min_range_m=0.0)).detect(0.0, [tiny], camera_pose)] == [1]


def test_camera_pose_checks() -> None:
    cam = AnalyticCamera(INTR)
    marker = Marker(5, 0.15, wall_pose([0.0, 0.0, 1.0]))
    pose = look_at([0.0, -1.0, 1.0], [0.0, 0.0, 1.0])
    for bad, message in ((np.eye(3), "shape"), ("pose", "array of numbers"),
                         (np.full((4, 4), np.nan), "finite"), (2.0 * pose, "rigid"),
                         (np.diag([1.0, 1.0, -1.0, 1.0]), "rigid"),  # a reflection
                         (pose + np.diag([0.0, 0.0, 0.0, 1e-7]), "rigid")):
        with pytest.raises(ValueError, match=message):
            cam.detect(0.0, [marker], bad)
    from missionlang.sim.camera import _rigid
    far = pose.copy()
    far[:3, 3] = [1e308, 1e308, 1e308]  # finite, though the sum of its entries is not
    assert np.array_equal(_rigid("camera_pose", far), far)
    nearly = pose.copy()
    nearly[:3, :3] *= 1.0 + 4e-7  # within the 1e-6 a rigid transform is allowed
    assert [d.marker_id for d in cam.detect(0.0, [marker], nearly)] == [5]


def test_look_at_is_unchanged_by_its_fast_cross_product() -> None:
    rng = np.random.default_rng(5)
    for _ in range(200):
        eye = rng.normal(size=3)
        target = eye + rng.normal(size=3)
        up = rng.normal(size=3)
        z = (target - eye) / np.linalg.norm(target - eye)
        x = np.cross(z, up)
        x /= np.linalg.norm(x)
        expected = np.eye(4)
        expected[:3, :3] = np.column_stack([x, np.cross(z, x), z])
        expected[:3, 3] = eye
        assert np.array_equal(look_at(eye, target, up), expected)


def test_look_at_checks_its_arguments() -> None:
    for args, message in ((([0.0, 0.0], [1.0, 0.0, 0.0]), "shape"),
                          (([0.0, 0.0, np.nan], [1.0, 0.0, 0.0]), "finite"),
                          ((np.array([0.0, 0.0, np.inf]), [1.0, 0.0, 0.0]), "finite"),
                          ((np.zeros(3), np.zeros(3)), "differ"),
                          ((np.zeros(3), np.array([0.0, 0.0, 2.0])), "parallel"),
                          ((np.zeros(3), np.ones(3), np.array([1.0, np.nan, 0.0])), "finite")):
        with pytest.raises(ValueError, match=message):
            look_at(*args)
    assert np.array_equal(look_at([0, -1, 1], (0, 0, 1), [0, 0, 1]),
                          look_at(np.array([0.0, -1.0, 1.0]), np.array([0.0, 0.0, 1.0])))


def test_detection_distance_is_the_norm_of_its_translation() -> None:
    rng = np.random.default_rng(8)
    for _ in range(500):
        stack = rng.normal(size=(3, 4, 4)) * 10.0 ** rng.integers(-3, 3)
        for translation in (stack[1, :3, 3], stack[2, 0, :3].copy()):
            d = MarkerDetection(1, np.eye(3), translation, np.zeros((4, 2)))
            assert d.distance_m == float(np.linalg.norm(translation))


def test_rendered_detect_searches_only_the_markers_region_and_finds_the_same() -> None:
    """detect() draws and searches the box around the decodable markers; detect_image() on
    the full rendered frame finds the same markers at (sub-millimetre) the same poses."""
    cam = RenderedCamera(INTR, seed=4)
    markers = [Marker(3, 0.12, wall_pose([-0.25, 0.0, 1.0], 0.3)),
               Marker(8, 0.10, wall_pose([0.2, 0.1, 1.15], -0.2)),
               Marker(9, 0.10, wall_pose([0.0, 0.2, 0.9], math.pi))]  # its back to the camera
    camera_pose = look_at([0.0, -1.2, 1.0], [0.0, 0.0, 1.0])
    fast = cam.detect(0.3, markers, camera_pose)
    full = cam.detect_image(cam.render(0.3, markers, camera_pose), markers, 0.3)
    assert [d.marker_id for d in fast] == [d.marker_id for d in full] == [3, 8]
    for a, b in zip(fast, full, strict=True):
        np.testing.assert_allclose(a.corners_px, b.corners_px, atol=0.2)
        np.testing.assert_allclose(a.translation_c_k_m, b.translation_c_k_m, atol=2e-3)
    away = look_at([0.0, -1.2, 1.0], [0.0, -2.0, 1.0])
    assert cam.detect(0.3, markers, away) == []  # nothing in view: no frame drawn at all


def test_noise_stream_is_the_seed_sequence_of_the_words() -> None:
    from missionlang.sim.camera import _stream
    for words in ((0, 0, 0), (3, 1_500_000, 11), (1, 2**32 + 7, 4)):
        assert np.array_equal(
            _stream(*words).standard_normal(7),
            np.random.default_rng(np.random.SeedSequence(list(words))).standard_normal(7))


def test_fast_noise_streams_draw_the_seed_sequence_numbers() -> None:
    """_NoiseStreams (numpy's seeding redone on Python ints, one generator reused) gives the
    generator of SeedSequence([seed, t_us, id]): the same PCG64 state and the same draws, for
    words across the 32-bit range and beyond it, whatever was asked before (calls in a random
    order, frames revisited, several seeds through one object)."""
    from missionlang.sim.camera import _NoiseStreams
    rng = np.random.default_rng(12)
    edges = [0, 1, 2**31, 2**32 - 1]
    words = [(int(s), int(t), int(i)) for s in edges for t in edges for i in edges]
    words += [(int(rng.integers(0, 2**32)), int(rng.integers(0, 2**32)),
               int(rng.integers(0, 50))) for _ in range(1500)]
    words += [(int(s), int(t), int(i)) for s in (0, 5) for t in rng.integers(0, 10**8, 40)
              for i in (0, 3, 49)]
    words += [(2**32, 0, 1), (1, 2**33 + 5, 2), (3, 4, 2**40)]  # more than 32 bits: numpy's
    order = rng.permutation(len(words))
    streams = _NoiseStreams()
    for k in [*order, *order[:100]]:
        w = words[k]
        reference = np.random.default_rng(np.random.SeedSequence(list(w)))
        fast = streams(*w)
        assert fast.bit_generator.state == reference.bit_generator.state, w
        assert fast.random() == reference.random()
        assert np.array_equal(fast.standard_normal(6), np.concatenate(
            [reference.standard_normal(3), reference.standard_normal(3)]))


def test_dot_is_the_one_of_the_matmul_stacks() -> None:
    """_dot (numpy's vecdot, where there is one) rounds as the (1 x 3) @ (3 x 1) stacks and
    the 1-D dot do, broadcast and on strided views alike."""
    from missionlang.sim.camera import _dot, _dot_matmul
    rng = np.random.default_rng(4)
    for _ in range(300):
        scale = 10.0 ** rng.integers(-6, 6)
        a, b = rng.normal(size=(6, 3)) * scale, rng.normal(size=(6, 3))
        assert np.array_equal(_dot(a, b), _dot_matmul(a, b))
        assert np.array_equal(_dot(a, b), [a[i] @ b[i] for i in range(6)])
        poses = rng.normal(size=(5, 4, 4))
        direction = rng.normal(size=(3, 5, 1, 3)) * scale
        assert np.array_equal(_dot(direction, poses[:, :3, 2]),
                              _dot_matmul(direction, poses[:, :3, 2]))
