"""Visual servoing with moments of SIFT features (Hoffmann et al. 2006), from Python.

The compiled part (siftservo._siftservo) binds the C++ servo library: SiftExtractor, Matcher,
FeatureTracker (the fast perception pipeline), ReferenceModel (teach, load, save), Controller (step -> twist, diagnostics), moments and the
interaction rows, with numpy arrays for images (uint8), keypoints ((N, 4): u, v, phi, sigma),
matches ((M, 2): reference, current), twists ((6,): T_x, T_y, T_z, omega_x, omega_y, omega_z in
the camera frame) and poses (4x4). C++ errors keep their messages: ValueError for invalid
arguments, ModelFileError (a RuntimeError) for model files.

Where the simulator is built, it binds the grasp demonstrator too: Scenario (load with
overrides), Episode (reset / step / servo_step / grasp, Gymnasium's shape) and the recordings
(Episode(record=DIR), load_recording(DIR)).
"""
from ._siftservo import *  # noqa: F401,F403
from .recording import load_recording  # noqa: F401

__version__ = "@PROJECT_VERSION@"
