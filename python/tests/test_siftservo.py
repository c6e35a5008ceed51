"""The siftservo module from Python: round trips, the controller's signs, a servo loop over a
synthetic planar scene, bad inputs."""
import math
import os
import pathlib
import stat

import cv2
import numpy as np
import pytest

import siftservo
from conftest import Z_REF, PlanarScene

DEG = math.pi / 180.0


# --- SIFT, matching, teaching, model files -----------------------------------------------------

def test_extract_gives_numpy_arrays(print_image):
    features = siftservo.SiftExtractor().extract(print_image, siftservo.Intrinsics())
    assert len(features) > 100
    k, d = features.keypoints, features.descriptors
    assert k.shape == (len(features), 4) and k.dtype == np.float64
    assert d.shape == (len(features), 128) and d.dtype == np.float32
    # u, v relative to the principal point; sigma positive; phi in (-pi, pi].
    assert np.all(np.abs(k[:, 0]) <= 160) and np.all(np.abs(k[:, 1]) <= 120)
    assert np.all(k[:, 3] > 0) and np.all(np.abs(k[:, 2]) <= math.pi)
    # A BGR image gives the same features as its grey version.
    bgr = cv2.cvtColor(print_image, cv2.COLOR_GRAY2BGR)
    assert len(siftservo.SiftExtractor().extract(bgr, siftservo.Intrinsics())) == len(features)


def test_matching_an_image_to_itself(print_image):
    extractor = siftservo.SiftExtractor()
    a = extractor.extract(print_image, siftservo.Intrinsics())
    result = siftservo.Matcher().match(a, a)
    assert result.verified and result.report.geometry_applied
    assert len(result) > 0.9 * len(a)
    m = result.matches
    assert m.shape == (len(result), 2) and np.array_equal(m[:, 0], m[:, 1])


def test_teach_refuses_nothing_on_a_textured_print(taught_model):
    assert len(taught_model) >= 100
    assert taught_model.report["candidates"] >= taught_model.report["after_ambiguity"] == len(taught_model)
    assert taught_model.z_ref == Z_REF
    assert taught_model.sift is not None


def test_model_round_trip(taught_model, tmp_path):
    path = tmp_path / "print.model"
    taught_model.save(path)
    loaded = siftservo.ReferenceModel.load(str(path))
    assert np.array_equal(loaded.features.keypoints, taught_model.features.keypoints)
    assert np.array_equal(loaded.features.descriptors, taught_model.features.descriptors)
    assert loaded.z_ref == taught_model.z_ref and loaded.planar == taught_model.planar
    assert loaded.intrinsics.fx == taught_model.intrinsics.fx and loaded.intrinsics.width == 320
    assert loaded.sift == taught_model.sift
    # Saving the loaded model writes the same bytes.
    again = tmp_path / "again.model"
    loaded.save(again)
    assert again.read_bytes() == path.read_bytes()


def test_teach_with_views_triangulates_depths(print_image):
    # Verification views of the plane from 2 cm left and right, warped by the plane's homography.
    K = siftservo.Intrinsics()
    views = []
    for dx in (-0.02, 0.02):
        X_RV = np.eye(4)
        X_RV[0, 3] = dx
        H = plane_homography(K, X_RV)
        views.append((cv2.warpPerspective(print_image, H, (320, 240), borderValue=128), X_RV))
    model = siftservo.ReferenceModel.teach(print_image, K, Z_REF, views=views)
    assert model.report["views"] == 2 and len(model) >= 50
    depths = model.depths
    assert depths.shape == (len(model),)
    assert abs(np.nanmedian(depths) - Z_REF) < 0.005
    assert model.planar


def test_the_tracker_follows_a_shifted_print(print_image):
    """FeatureTracker: a SIFT frame, then tracked frames whose features moved with the image."""
    intrinsics = siftservo.Intrinsics()
    reference = siftservo.SiftExtractor().extract(print_image, intrinsics)
    tracker = siftservo.FeatureTracker(sift_period=4)
    sources = []
    for k in range(5):
        shift = np.float32([[1, 0, 0.8 * k], [0, 1, -0.5 * k]])
        frame = cv2.warpAffine(print_image, shift, (print_image.shape[1], print_image.shape[0]),
                               borderMode=cv2.BORDER_REFLECT)
        seen = tracker.process(frame, intrinsics, reference)
        sources.append(seen.source)
        assert seen.matched.verified and len(seen.matched) > 40
        m = seen.matched.matches
        moved = seen.current.keypoints[m[:, 1], :2] - reference.keypoints[m[:, 0], :2]
        assert np.median(np.abs(moved[:, 0] - 0.8 * k)) < 0.3
        assert np.median(np.abs(moved[:, 1] + 0.5 * k)) < 0.3
        assert set(seen.times_ms) == {"sift", "match", "track"}
    assert sources[0] == "sift (full frame)" and sources[1:4] == ["tracked"] * 3 and sources[4].startswith("sift")
    with pytest.raises(ValueError, match="does not fit the intrinsics"):
        tracker.process(np.zeros((10, 10), np.uint8), intrinsics, reference)


def test_load_errors_keep_their_messages(tmp_path):
    missing = tmp_path / "none.model"
    with pytest.raises(siftservo.ModelFileError, match="none.model"):
        siftservo.ReferenceModel.load(missing)
    bad = tmp_path / "bad.model"
    bad.write_text("not a model\n")
    with pytest.raises(siftservo.ModelFileError, match="bad.model") as error:
        siftservo.ReferenceModel.load(bad)
    assert isinstance(error.value, RuntimeError)


# --- moments and the controller ----------------------------------------------------------------

def test_moments_of_identical_sets_are_zero(scene):
    k, _ = scene.observe(np.eye(4))
    m = siftservo.moments(k, k, z_ref=Z_REF)
    assert m.n == len(k)
    assert all(m.valid.values())
    assert max(abs(e) for e in m.error.values()) < 1e-9
    assert m.depth_estimate == pytest.approx(Z_REF)
    L = siftservo.interaction_rows(m, Z_REF, scene.K.focal)
    assert L.shape == (9, 6) and np.all(np.isfinite(L))


def test_moments_see_a_roll(scene):
    k0, ids0 = scene.observe(np.eye(4))
    X_RC = np.eye(4)
    c, s = math.cos(10 * DEG), math.sin(10 * DEG)
    X_RC[:2, :2] = [[c, -s], [s, c]]  # the camera turned by +10 deg about its optical axis
    k1, ids1 = scene.observe(X_RC)
    common = np.intersect1d(ids0, ids1)
    matches = np.column_stack([np.searchsorted(ids0, common), np.searchsorted(ids1, common)])
    m = siftservo.moments(k0, k1, matches)
    # The image content turned by -10 deg: delta_gamma = phi^ - phi = +10 deg.
    assert m.delta_gamma == pytest.approx(10 * DEG, abs=1e-6)


def step_from(scene, kind, X_RC):
    k0, _ = scene.observe(np.eye(4))
    k1, ids = scene.observe(X_RC)
    controller = siftservo.Controller(k0, Z_REF, scene.K.focal, kind=kind, image_width=320, image_height=240)
    matches = np.column_stack([ids, np.arange(len(ids))])
    return controller.step(matches, k1, verified=True)


@pytest.mark.parametrize("kind", ["jacobian", "decoupled", "weighted", "point", "staged"])
@pytest.mark.parametrize("axis, offset", [(0, 0.01), (0, -0.01), (1, 0.01), (2, -0.02), (2, 0.02)])
def test_translation_gives_the_opposite_twist(scene, kind, axis, offset):
    X_RC = np.eye(4)
    X_RC[axis, 3] = offset  # the camera displaced along its own axis
    twist, diagnostics = step_from(scene, kind, X_RC)
    assert twist.shape == (6,)
    assert diagnostics.used > 20, diagnostics.status
    # The twist brings the camera back: opposite sign on that axis, and that axis dominates.
    assert np.sign(twist[axis]) == -np.sign(offset), (twist, diagnostics.status)
    assert abs(twist[axis]) >= np.max(np.abs(twist[:3])) - 1e-12


@pytest.mark.parametrize("kind", ["jacobian", "decoupled", "weighted", "point", "staged"])
@pytest.mark.parametrize("angle", [15 * DEG, -15 * DEG])
def test_roll_gives_the_opposite_rotation(scene, kind, angle):
    X_RC = np.eye(4)
    c, s = math.cos(angle), math.sin(angle)
    X_RC[:2, :2] = [[c, -s], [s, c]]  # the camera turned about its optical axis
    twist, _ = step_from(scene, kind, X_RC)
    assert np.sign(twist[5]) == -np.sign(angle), twist
    assert abs(twist[5]) > 10 * np.max(np.abs(twist[3:5]))


@pytest.mark.parametrize("kind", ["staged", "decoupled"])
def test_servo_loop_over_a_planar_scene_converges(scene, kind):
    reference, _ = scene.observe(np.eye(4))
    controller = siftservo.Controller(reference, Z_REF, scene.K.focal, kind=kind, image_width=320, image_height=240)
    X_RC = siftservo.pose_from_task(0.02, -0.015, 0.03, 8 * DEG, -6 * DEG, -30 * DEG)
    start = siftservo.task_error(X_RC)
    for _ in range(300):
        current, ids = scene.observe(X_RC)
        matches = np.column_stack([ids, np.arange(len(ids))])
        twist, diagnostics = controller.step(matches, current)
        X_RC = siftservo.integrate_twist(X_RC, twist)
        error = siftservo.task_error(X_RC)
        if np.max(np.abs(error[:3])) < 0.1 and np.max(np.abs(error[3:])) < 0.05:
            break
    assert np.max(np.abs(start[:3])) >= 20.0  # it started far off (mm)
    assert np.max(np.abs(error[:3])) < 0.1, error  # mm
    assert np.max(np.abs(error[3:])) < 0.05, error  # deg
    assert diagnostics.confident


def test_controller_from_a_model_steps_on_a_frame(taught_model, print_image):
    current_image = cv2.warpAffine(print_image, cv2.getRotationMatrix2D((159.5, 119.5), 10.0, 1.05), (320, 240),
                                   borderValue=128)
    extractor = taught_model.extractor()
    current = extractor.extract(current_image, taught_model.intrinsics)
    matched = taught_model.matcher().match(taught_model.features, current)
    controller = siftservo.Controller(taught_model, kind="decoupled")
    twist, diagnostics = controller.step(matched, current)
    assert diagnostics.status == "ok" and diagnostics.used >= 20
    # The image is closer and turned by +10 deg (counter-clockwise as displayed): back away, turn.
    assert twist[2] < 0 and abs(twist[5]) > 1e-3


# --- bad inputs --------------------------------------------------------------------------------

def test_bad_images_raise_clear_errors():
    extractor, K = siftservo.SiftExtractor(), siftservo.Intrinsics()
    with pytest.raises(TypeError, match="image must be uint8.*float64"):
        extractor.extract(np.zeros((240, 320)), K)
    with pytest.raises(ValueError, match=r"image must have shape .*got \(240, 320, 2\)"):
        extractor.extract(np.zeros((240, 320, 2), np.uint8), K)
    with pytest.raises(ValueError, match="image is empty"):
        extractor.extract(np.zeros((0, 0), np.uint8), K)
    with pytest.raises(TypeError, match="image must be a numpy array"):
        extractor.extract([[1, 2], [3, 4]], K)
    with pytest.raises(ValueError, match="mask must have shape"):
        extractor.extract(np.zeros((240, 320), np.uint8), K, mask=np.zeros((2, 2, 2), np.uint8))
    with pytest.raises(ValueError, match="image is empty"):
        siftservo.ReferenceModel.teach(np.zeros((0, 320), np.uint8), K, Z_REF)


def test_bad_arrays_raise_clear_errors(scene):
    k, _ = scene.observe(np.eye(4))
    with pytest.raises(ValueError, match=r"reference must have shape \(N, 4\).*got \(80, 3\)"):
        siftservo.Controller(k[:, :3], Z_REF, 300.0)
    with pytest.raises(TypeError, match="reference must be a float array"):
        siftservo.Controller(k.astype(np.int64), Z_REF, 300.0)
    controller = siftservo.Controller(k, Z_REF, 300.0, kind="decoupled")
    with pytest.raises(ValueError, match=r"matches must have shape \(M, 2\)"):
        controller.step(np.zeros((3, 3), np.int64), k)
    with pytest.raises(TypeError, match="matches must be an integer array"):
        controller.step(np.zeros((3, 2)), k)
    with pytest.raises(ValueError, match="z_ref must be finite and > 0"):
        siftservo.Controller(k, -1.0, 300.0)
    with pytest.raises(ValueError, match="unknown controller 'ibvs'"):
        siftservo.Controller(k, Z_REF, 300.0, kind="ibvs")
    with pytest.raises(ValueError, match="gains must hold 6 numbers"):
        siftservo.Controller(k, Z_REF, 300.0, gains=[0.1, 0.2])
    with pytest.raises(ValueError, match=r"X_WC must have shape \(4, 4\)"):
        siftservo.integrate_twist(np.eye(3), np.zeros(6))
    with pytest.raises(ValueError, match="not a rigid transform"):
        siftservo.task_error(2 * np.eye(4))


def test_cpp_errors_keep_their_messages():
    # std::invalid_argument from the C++ library, with its message.
    with pytest.raises(ValueError, match=r"Intrinsics: square pixels required \(fx == fy\)"):
        siftservo.Intrinsics(fx=300, fy=310)
    a = siftservo.KeypointSet(np.zeros((3, 4)), np.zeros((3, 128), np.float32))
    b = siftservo.KeypointSet(np.zeros((3, 4)), np.zeros((3, 64), np.float32))
    with pytest.raises(ValueError, match="descriptor"):
        siftservo.Matcher().match(a, b)
    with pytest.raises(ValueError, match="unknown geometric model 'affine'"):
        siftservo.Matcher(geometric_model="affine")


def test_docstrings_come_from_the_cpp_comments():
    assert "twist" in siftservo.Controller.step.__doc__
    assert "bit exact" in siftservo.ReferenceModel.save.__doc__
    assert "square pixels" in siftservo.Intrinsics.__doc__
    assert "Lowe's ratio" in siftservo.Matcher.__doc__


# --- helpers -----------------------------------------------------------------------------------

def plane_homography(K, X_RV):
    """Reference-image pixels -> view pixels for the plane z = Z_REF of the reference camera."""
    X_VR = np.linalg.inv(X_RV)
    n = np.array([0.0, 0.0, 1.0])
    H = K.matrix() @ (X_VR[:3, :3] + np.outer(X_VR[:3, 3], n) / Z_REF) @ np.linalg.inv(K.matrix())
    return H / H[2, 2]


def test_visual_servo_steps_as_the_parts_wired_by_hand(taught_model, print_image):
    current_image = cv2.warpAffine(print_image, cv2.getRotationMatrix2D((159.5, 119.5), 10.0, 1.05), (320, 240),
                                   borderValue=128)
    pipeline = siftservo.VisualServo(taught_model, kind="decoupled")
    twist, diagnostics, info = pipeline.step(current_image)
    current = taught_model.extractor().extract(current_image, taught_model.intrinsics)
    matched = taught_model.matcher().match(taught_model.features, current)
    by_hand, by_hand_diagnostics = siftservo.Controller(taught_model, kind="decoupled").step(matched, current)
    assert np.array_equal(twist, by_hand)
    assert info["matched"] == len(matched) and info["detected"] == len(current) and info["view"] == 0
    assert diagnostics.status == by_hand_diagnostics.status == "ok" and not diagnostics.holds
    # Nothing in view: the pipeline holds and says why, it does not raise.
    twist, diagnostics, info = pipeline.step(np.full((240, 320), 128, np.uint8))
    assert diagnostics.holds and diagnostics.hold_reason == "no matches" and not twist.any()
    with pytest.raises(ValueError):
        pipeline.step(np.zeros((120, 160), np.uint8))  # not the model's camera size


def test_a_model_tracked_by_its_edges_says_so_and_searches_without_its_object():
    seed = pathlib.Path(__file__).resolve().parents[2] / "fuzz" / "corpus" / "reference_model" / "three_features_edges.model"
    pipeline = siftservo.VisualServo(siftservo.ReferenceModel.load(str(seed)))
    twist, diagnostics, info = pipeline.step(np.full((240, 320), 128, np.uint8))
    assert info["perception"] == "edges" and not info["edges_ok"]
    assert "contour samples on an image edge" in info["edges_reason"]
    # Nothing tracked yet: the staged law's search turns the camera (no residual).
    assert diagnostics.phase == "search" and not twist[:3].any()


def test_images_beyond_the_size_limit_are_refused_before_any_copy():
    extractor = siftservo.SiftExtractor()
    huge = np.broadcast_to(np.zeros((1, 1), np.uint8), (100000, 100000))  # a view: no 10 GB behind it
    with pytest.raises(ValueError, match="at most 16384 px a side"):
        extractor.extract(huge, siftservo.Intrinsics())
    with pytest.raises(ValueError, match="64 Mpx"):
        extractor.extract(np.broadcast_to(np.zeros((1, 1), np.uint8), (16000, 16000)), siftservo.Intrinsics())


def test_keypoint_arrays_beyond_the_limit_are_refused_before_any_work():
    k = np.zeros((100001, 4))
    k[:, 3] = 2.0
    with pytest.raises(ValueError, match="reference has 100001 rows: at most 100000 keypoints"):
        siftservo.Controller(k, Z_REF, 300.0)


def test_a_uniform_image_teaches_no_model():
    with pytest.raises(ValueError, match="image: no feature was verified .*no texture"):
        siftservo.ReferenceModel.teach(np.zeros((240, 320), np.uint8), siftservo.Intrinsics(), Z_REF)


def test_save_and_load_never_touch_devices_or_fifos(taught_model, tmp_path):
    # A save renames only onto a regular file or a missing name: /dev/full stays a device.
    with pytest.raises(siftservo.ModelFileError, match="/dev/full: exists and is not a regular file"):
        taught_model.save("/dev/full")
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)
    assert not os.path.exists("/dev/full.partial")
    # A device or a FIFO is not read (/dev/zero used to be read to 2.2 GB; a FIFO blocked).
    with pytest.raises(siftservo.ModelFileError, match="/dev/zero: not a regular file"):
        siftservo.ReferenceModel.load("/dev/zero")
    fifo = tmp_path / "model.fifo"
    os.mkfifo(fifo)
    with pytest.raises(siftservo.ModelFileError, match="not a regular file"):
        siftservo.ReferenceModel.load(fifo)
    assert stat.S_ISFIFO(os.stat(fifo).st_mode)
