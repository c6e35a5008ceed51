"""Property tests of the binding's array arguments (Debian's python3-hypothesis): whatever array
comes in (any shape, dtype, NaN, inf, indices out of range), the module raises TypeError or
ValueError naming the argument, or returns a finite result; it never crashes or returns NaN."""
import numpy as np
import pytest

import siftservo

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from hypothesis.extra import numpy as hnp  # noqa: E402

Z_REF = 0.13
SETTINGS = settings(max_examples=80, deadline=None, derandomize=True)

floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
shapes = hnp.array_shapes(min_dims=1, max_dims=3, min_side=0, max_side=12)


def reference_keypoints(n=30, seed=1):
    rng = np.random.default_rng(seed)
    k = np.zeros((n, 4))
    k[:, 0] = rng.uniform(-140, 140, n)
    k[:, 1] = rng.uniform(-100, 100, n)
    k[:, 2] = rng.uniform(-np.pi, np.pi, n)
    k[:, 3] = rng.uniform(1.5, 6.0, n)
    return k


@SETTINGS
@given(current=hnp.arrays(np.float64, st.tuples(st.integers(0, 40), st.just(4)), elements=floats),
       matches=hnp.arrays(np.int64, st.tuples(st.integers(0, 40), st.just(2)), elements=st.integers(-5, 45)),
       kind=st.sampled_from(["jacobian", "decoupled", "weighted", "point", "staged"]))
def test_controller_step_takes_any_keypoints_and_matches(current, matches, kind):
    controller = siftservo.Controller(reference_keypoints(), Z_REF, 300.0, kind=kind, image_width=320,
                                      image_height=240)
    try:
        twist, diagnostics = controller.step(matches, current)
    except (TypeError, ValueError) as e:
        assert "current" in str(e) or "matches" in str(e), str(e)
        return
    assert twist.shape == (6,) and np.all(np.isfinite(twist))


@SETTINGS
@given(reference=hnp.arrays(hnp.floating_dtypes() | hnp.integer_dtypes(), shapes, elements=None))
def test_controllers_refuse_bad_reference_arrays_by_name(reference):
    try:
        siftservo.Controller(reference, Z_REF, 300.0)
    except (TypeError, ValueError) as e:
        assert "reference" in str(e), str(e)


@SETTINGS
@given(image=hnp.arrays(np.uint8, hnp.array_shapes(min_dims=2, max_dims=3, min_side=0, max_side=48)))
def test_sift_takes_any_small_image_or_says_why_not(image):
    extractor = siftservo.SiftExtractor()
    K = siftservo.Intrinsics()
    try:
        keypoints = extractor.extract(image, K)
    except (TypeError, ValueError) as e:
        assert "image" in str(e), str(e)
        return
    k = keypoints.keypoints
    assert k.ndim == 2 and k.shape[1] == 4 and np.all(np.isfinite(k))


@SETTINGS
@given(matrix=hnp.arrays(np.float64, st.tuples(st.integers(0, 5), st.integers(0, 5)), elements=floats))
def test_poses_are_rigid_transforms_or_refused_by_name(matrix):
    try:
        e = siftservo.task_error(matrix)
    except (TypeError, ValueError) as err:
        assert "X_RC" in str(err), str(err)
        return
    assert all(np.isfinite(v) for v in (e if isinstance(e, tuple) else np.asarray(e).ravel()))


@SETTINGS
@given(twist=hnp.arrays(np.float64, st.integers(0, 8), elements=floats))
def test_twists_hold_six_finite_numbers_or_are_refused_by_name(twist):
    try:
        X = siftservo.integrate_twist(np.eye(4), twist)
    except (TypeError, ValueError) as e:
        assert "twist" in str(e), str(e)
        return
    assert np.asarray(X).shape == (4, 4) and np.all(np.isfinite(X))
