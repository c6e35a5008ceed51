#!/usr/bin/env python3
"""Servo and grasp with a control law of your own, written here in numpy: position-based.

The simulator runs the paper's experiment on the 6-DOF arm; the library's pipeline reports, on
every frame, which of the target's reference features it matched (info["pipeline"]["points"]:
current u, v and reference u_ref, v_ref in pixels). This law does not use the library's
controllers: it lifts the reference points onto the face plane (z_ref in front of the reference
camera), estimates the reference camera's pose in the current camera with OpenCV's PnP, and
commands the classical position-based twist

    omega = gain * theta_u(R_CR),   v = gain * t_CR + t_CR x omega      (m/s, rad/s over one period)

which drives t_CR and R_CR exponentially to zero. Once the estimate is within 1 mm and 0.5 deg
for three frames in a row it calls grasp(): approach, close, lift, verify and place.

    PYTHONPATH=build/python python3 examples/python/own_controller.py [--scenario F] [--robot arm6]

Exit 0 when the target was grasped.
"""
import argparse
import math
import os
import sys

import cv2
import numpy as np

import siftservo

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def pose_of_reference(points, K, z_ref):
    """(R_CR, t_CR) of the reference camera in the current one from matched pixels, or None."""
    if len(points) < 8:
        return None
    current = points[:, 0:2].astype(np.float64)
    reference = points[:, 2:4].astype(np.float64)
    # The reference features lie on the face plane, z_ref in front of the reference camera.
    rays = np.linalg.solve(K, np.vstack([reference.T, np.ones(len(reference))])).T
    P_R = rays * (z_ref / rays[:, 2:3])
    ok, rvec, tvec, inliers = cv2.solvePnPRansac(P_R, current, K, None, reprojectionError=2.0,
                                                 iterationsCount=200, flags=cv2.SOLVEPNP_ITERATIVE)
    if not ok or inliers is None or len(inliers) < 8:
        return None
    idx = inliers[:, 0]
    ok, rvec, tvec = cv2.solvePnP(P_R[idx], current[idx], K, None, rvec, tvec, True, cv2.SOLVEPNP_ITERATIVE)
    if not ok:
        return None
    return rvec.reshape(3), tvec.reshape(3)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default=os.path.join(ROOT, "scenarios", "paper_experiment.yaml"))
    parser.add_argument("--robot", default="arm6")
    parser.add_argument("--gain", type=float, default=0.3, help="per control period")
    parser.add_argument("--model-dir", default=None)
    parser.add_argument("--steps", type=int, default=150)
    args = parser.parse_args()

    episode = siftservo.Episode(args.scenario, robot=args.robot, model_dir=args.model_dir)
    period = episode.scenario.control["period"]
    K = episode.camera_matrix
    obs, info = episode.reset(seed=1)
    print("scenario %s on %s: %d targets; start error %s mm/deg"
          % (episode.scenario.name, args.robot, len(episode.scenario.targets), np.round(info["task_error"], 1)))
    # The pipeline's view of the first frame: a zero twist (the camera stays still) brings it.
    obs, reward, terminated, truncated, info = episode.step(np.zeros(6))
    settled = 0
    for k in range(args.steps):
        estimate = pose_of_reference(info["pipeline"]["points"], K, episode.reference_depth)
        if estimate is None:
            twist = np.zeros(6)  # too few matches: hold still
            settled = 0
        else:
            theta_u, t = estimate
            error_mm, error_deg = 1e3 * np.linalg.norm(t), math.degrees(np.linalg.norm(theta_u))
            settled = settled + 1 if error_mm < 1.0 and error_deg < 0.5 else 0
            if k % 5 == 0 or settled:
                print("step %3d: PnP error %7.2f mm %6.2f deg, true %s" % (
                    k, error_mm, error_deg, np.round(info["task_error"], 2)))
            if settled >= 3:
                break
            omega = args.gain * theta_u
            v = args.gain * t + np.cross(t, omega)
            twist = np.concatenate([v, omega]) / period
        obs, reward, terminated, truncated, info = episode.step(twist)
        if terminated or truncated:
            print("episode ended: %s" % (info["outcome"] or info["fault"]))
            return 1
    outcome = episode.grasp()
    print("grasp: %s (lifted %.0f mm)%s" % ("grasped" if outcome["grasped"] else "failed",
                                             1e3 * outcome["lift_height_m"],
                                             "" if outcome["grasped"] else ": " + outcome["failure"]))
    return 0 if outcome["grasped"] else 1


if __name__ == "__main__":
    sys.exit(main())
