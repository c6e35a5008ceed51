"""Shared scenes for the tests of the siftservo module: a textured print and a synthetic planar
scene of keypoints (points on a plane projected by a pinhole camera, no rendering)."""
import cv2
import numpy as np
import pytest

import siftservo

Z_REF = 0.13


def textured_print(width=320, height=240, seed=7):
    """Random discs, bars and words on grey: enough stable SIFT features for teaching."""
    image = np.full((height, width), 128, np.uint8)
    rng = np.random.default_rng(seed)
    for k in range(150):
        c = (int(rng.integers(10, width - 10)), int(rng.integers(10, height - 10)))
        grey = int(rng.integers(0, 255))
        if k % 3 == 0:
            cv2.circle(image, c, int(rng.integers(3, 14)), grey, -1, cv2.LINE_AA)
        elif k % 3 == 1:
            cv2.rectangle(image, c, (c[0] + int(rng.integers(4, 24)), c[1] + int(rng.integers(3, 10))), grey, -1)
        else:
            cv2.putText(image, "SIFT", c, cv2.FONT_HERSHEY_SIMPLEX, 0.4, grey, 1, cv2.LINE_AA)
    return image


class PlanarScene:
    """Points on the fronto-parallel plane z = Z_REF of the reference camera, each with a physical
    size (sigma = f size / Z) and an in-plane direction (its image direction is phi)."""

    def __init__(self, n=80, seed=1, intrinsics=None):
        self.K = intrinsics or siftservo.Intrinsics()
        rng = np.random.default_rng(seed)
        self.points = np.column_stack([rng.uniform(-0.06, 0.06, n), rng.uniform(-0.045, 0.045, n), np.full(n, Z_REF)])
        angle = rng.uniform(-np.pi, np.pi, n)
        self.directions = np.column_stack([np.cos(angle), np.sin(angle), np.zeros(n)])
        self.sizes = rng.uniform(0.0015, 0.005, n)

    def observe(self, X_RC):
        """Keypoints (N, 4) seen by a camera at X_RC (4x4, in the reference camera frame) and the
        index of the scene point of each row."""
        X_CR = np.linalg.inv(X_RC)
        R, t = X_CR[:3, :3], X_CR[:3, 3]
        p = self.points @ R.T + t
        q = (self.points + 1e-4 * self.directions) @ R.T + t
        f = self.K.focal
        u, v = f * p[:, 0] / p[:, 2], f * p[:, 1] / p[:, 2]
        uq, vq = f * q[:, 0] / q[:, 2], f * q[:, 1] / q[:, 2]
        phi = np.arctan2(vq - v, uq - u)
        sigma = f * self.sizes / p[:, 2]
        seen = (p[:, 2] > 0) & (np.abs(u) < self.K.width / 2 - 2) & (np.abs(v) < self.K.height / 2 - 2)
        ids = np.flatnonzero(seen)
        return np.column_stack([u, v, phi, sigma])[ids], ids


@pytest.fixture
def scene():
    return PlanarScene()


@pytest.fixture(scope="session")
def print_image():
    return textured_print()


@pytest.fixture(scope="session")
def taught_model(print_image):
    return siftservo.ReferenceModel.teach(print_image, siftservo.Intrinsics(), Z_REF)
