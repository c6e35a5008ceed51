#!/usr/bin/env python3
"""Record three seeded episodes of the built-in servo into a folder, then load them back.

Each reset draws the scenario's domain randomisation (here added with overrides: light direction
and strength, ambient light, camera noise, the objects' placement and the start) from its seed, so
that seed k is the same world on every run. The recorder writes every servo step's frame, camera
pose, commanded twist, matches and true task error (docs/outputs.md, "Recordings");
siftservo.load_recording reads them back as numpy arrays.

    PYTHONPATH=build/python python3 examples/python/record_dataset.py [--out DIR] [--seeds 1 2 3]

Exit 0 when every episode grasped its target and the recording loads back with one row per step.
"""
import argparse
import os
import sys
import tempfile

import numpy as np

import siftservo

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

RANDOMIZE = {
    "light_rotation_deg": [-45, 45],
    "light_intensity": [0.8, 1.2],
    "ambient": [0.3, 0.4],
    "noise_sigma": [0, 2],
    "object_xy_mm": [-15, 15],
    "object_yaw_deg": [-15, 15],
    "start_xyz_mm": [-10, 10],
    "start_rpy_deg": [-5, 5],
}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenario", default=os.path.join(ROOT, "scenarios", "paper_experiment.yaml"))
    parser.add_argument("--out", default=None, help="the recording folder (default: a new temporary one)")
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    parser.add_argument("--model-dir", default=None)
    args = parser.parse_args()
    out = args.out or tempfile.mkdtemp(prefix="siftservo-recording-")
    if os.path.isdir(out) and os.listdir(out):
        parser.error("--out %s is not empty: give a new or empty folder" % out)

    episode = siftservo.Episode(args.scenario, overrides={"episode.randomize": RANDOMIZE},
                                model_dir=args.model_dir, record=out)
    steps = []
    for seed in args.seeds:
        obs, info = episode.reset(seed=seed)
        n = 0
        while not episode.done:
            obs, reward, terminated, truncated, info = episode.servo_step()
            n += 1
            if info["converged"]:
                outcome = episode.grasp()
                print("seed %d: %d servo steps, %s, true error at the approach %s mm/deg" % (
                    seed, n, "grasped" if outcome["grasped"] else "failed: " + outcome["failure"],
                    np.round(outcome["final_task_error"], 2)))
        steps.append(episode.result()["steps"])
    episode.close()

    recording = siftservo.load_recording(out)
    ok = len(recording) == len(args.seeds)
    for e in recording:
        n = len(e["index"])
        print("%s: seed %d, %d steps, frames %s, X_WC %s, twist %s, task_error %s, %d matches in step 0, "
              "light turned %.1f deg, success %s" % (
                  e["name"], e["meta"]["seed"], n, e["frames"].shape, e["X_WC"].shape, e["twist"].shape,
                  e["task_error"].shape, len(e["matches"][0]) if n else 0,
                  e["meta"]["randomized"]["light_rotation_deg"], e["meta"]["success"]))
        ok = ok and n > 0 and e["frames"].shape[0] == n and e["X_WC"].shape == (n, 4, 4) and e["meta"]["success"]
    print("recording: %s (%s)" % (out, "ok" if ok else "FAILED"))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
