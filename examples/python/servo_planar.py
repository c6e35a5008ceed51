#!/usr/bin/env python3
"""Servo a camera onto a planar print in a plain numpy/OpenCV loop, no simulator.

The print lies on the plane z = 0.13 m in front of the reference camera. Each frame is the print
warped by the homography of the camera's current pose; the loop teaches a reference model from
the reference view, then per step: SIFT -> match -> controller -> twist -> move the camera (the
SE(3) exponential of the twist). It prints the task-space error per step (mm, deg) and exits 0
when the camera is back within 1 mm and 0.5 deg of the reference pose.

    PYTHONPATH=build/python python3 examples/python/servo_planar.py [--controller staged] [--steps 150]
"""
import argparse
import math
import sys

import cv2
import numpy as np

import siftservo

Z_REF = 0.13        # [m] camera to the print at the reference pose
PRINT_SIZE = 0.24   # [m] width of the print (its height follows the texture's aspect)
DEG = math.pi / 180.0


def make_print(width=960, height=720, seed=3):
    """A texture-rich print: random discs, bars and words on grey, lightly blurred."""
    rng = np.random.default_rng(seed)
    image = np.full((height, width), 128, np.uint8)
    for k in range(900):
        c = (int(rng.integers(0, width)), int(rng.integers(0, height)))
        grey = int(rng.integers(0, 255))
        if k % 3 == 0:
            cv2.circle(image, c, int(rng.integers(4, 30)), grey, -1, cv2.LINE_AA)
        elif k % 3 == 1:
            cv2.rectangle(image, c, (c[0] + int(rng.integers(6, 50)), c[1] + int(rng.integers(4, 20))), grey, -1)
        else:
            cv2.putText(image, "servo", c, cv2.FONT_HERSHEY_SIMPLEX, float(rng.uniform(0.5, 1.2)), grey, 2, cv2.LINE_AA)
    return cv2.GaussianBlur(image, (3, 3), 0.8)


def print_to_camera(K, X_RC, print_shape):
    """Homography from print pixels to the pixels of a camera at X_RC (4x4, in the reference frame).

    Print pixel (c, r) is the point p_R = (x0 + s c, y0 + s r, Z_REF) of the reference camera frame,
    centred on its optical axis; the camera sees K (R_CR p_R + t_CR).
    """
    height, width = print_shape
    s = PRINT_SIZE / width
    x0, y0 = -s * (width - 1) / 2.0, -s * (height - 1) / 2.0
    X_CR = np.linalg.inv(X_RC)
    R, t = X_CR[:3, :3], X_CR[:3, 3]
    A = np.column_stack([s * R[:, 0], s * R[:, 1], R @ np.array([x0, y0, Z_REF]) + t])
    return K.matrix() @ A


def render(texture, K, X_RC):
    H = print_to_camera(K, X_RC, texture.shape)
    return cv2.warpPerspective(texture, H, (K.width, K.height), flags=cv2.INTER_LINEAR, borderValue=128)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--controller", default="staged", help="staged, jacobian, decoupled, weighted or point")
    parser.add_argument("--steps", type=int, default=150)
    args = parser.parse_args()

    K = siftservo.Intrinsics(fx=300, cx=159.5, cy=119.5, width=320, height=240)
    texture = make_print()

    # Teach at the reference pose (the reference image alone: the ambiguity check only).
    model = siftservo.ReferenceModel.teach(render(texture, K, np.eye(4)), K, Z_REF)
    print(f"model: {len(model)} features, z_ref {model.z_ref} m")
    extractor, matcher = model.extractor(), model.matcher()
    controller = siftservo.Controller(model, kind=args.controller)

    # Start 30 mm right, 20 mm down, 30 mm farther, tilted by 8 and -6 deg and rolled by 25 deg.
    X_RC = siftservo.pose_from_task(0.03, -0.02, 0.03, 8 * DEG, -6 * DEG, 25 * DEG)
    converged = False
    for step in range(args.steps):
        frame = render(texture, K, X_RC)
        current = extractor.extract(frame, K)
        matched = matcher.match(model.features, current)
        twist, diagnostics = controller.step(matched, current)
        X_RC = siftservo.integrate_twist(X_RC, twist)
        e = siftservo.task_error(X_RC)  # x, y, z [mm], alpha, beta, gamma [deg]
        print(f"step {step:3d}: {len(matched):3d} matches, {diagnostics.phase or diagnostics.status:6s} "
              f"error x {e[0]:7.2f} y {e[1]:7.2f} z {e[2]:7.2f} mm, "
              f"alpha {e[3]:6.2f} beta {e[4]:6.2f} gamma {e[5]:7.2f} deg")
        if np.max(np.abs(e[:3])) < 1.0 and np.max(np.abs(e[3:])) < 0.5:
            converged = True
            break
    print("converged" if converged else "not converged")
    return 0 if converged else 1


if __name__ == "__main__":
    sys.exit(main())
