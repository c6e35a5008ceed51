#!/usr/bin/env python3
"""Python overhead of an episode: the same scenario stepped from Python with servo_step() and
grasp(), against `siftservo run`, side by side in one run (alternating, ROUNDS rounds each).

Both start a fresh process, load the scenario and reuse the same taught models (taught once
before the timing), run the episode and end; `siftservo run` also writes its summary, log and
plots, the Python side nothing. Prints a JSON object: the median wall times of each, and
`python_overhead` = python / run - 1 (the acceptance bar is <= 0.10).

    PYTHONPATH=build/python python3 bench/python_episode_overhead.py [--siftservo build/app/siftservo]
        [--scenario scenarios/paper_experiment.yaml] [--rounds 5] [--robot arm6]
"""
import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

PYTHON_EPISODE = r"""
import sys, siftservo
scenario, models, robot = sys.argv[1], sys.argv[2], sys.argv[3] or None
episode = siftservo.Episode(scenario, model_dir=models, robot=robot)
episode.reset()
while not episode.done:
    obs, reward, terminated, truncated, info = episode.servo_step()
    if info["converged"]:
        episode.grasp()
sys.exit(0 if episode.result()["success"] else 1)
"""


def timed(command, env=None):
    start = time.perf_counter()
    status = subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env).returncode
    return time.perf_counter() - start, status


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--siftservo", default=os.path.join(ROOT, "build", "app", "siftservo"))
    parser.add_argument("--scenario", default=os.path.join(ROOT, "scenarios", "paper_experiment.yaml"))
    parser.add_argument("--robot", default="")
    parser.add_argument("--rounds", type=int, default=5)
    args = parser.parse_args()
    work = tempfile.mkdtemp(prefix="siftservo-overhead-")
    try:
        out = os.path.join(work, "run")
        robot = ["--robot", args.robot] if args.robot else []
        # Teach once; both sides then reuse the models in out/models.
        subprocess.run([args.siftservo, "run", args.scenario, "--out", out, "--quiet"] + robot,
                       stdout=subprocess.DEVNULL, check=False)
        models = os.path.join(out, "models")
        run_times, python_times = [], []
        for _ in range(args.rounds):
            t, status = timed([args.siftservo, "run", args.scenario, "--out", out, "--force", "--quiet"] + robot)
            if status != 0:
                sys.exit("siftservo run failed (exit %d)" % status)
            run_times.append(t)
            t, status = timed([sys.executable, "-c", PYTHON_EPISODE, args.scenario, models, args.robot])
            if status != 0:
                sys.exit("the Python episode failed (exit %d)" % status)
            python_times.append(t)
        run_s, python_s = statistics.median(run_times), statistics.median(python_times)
        print(json.dumps({
            "scenario": os.path.relpath(args.scenario, ROOT),
            "robot": args.robot or "the scenario's",
            "rounds": args.rounds,
            "siftservo_run_s": round(run_s, 3),
            "python_servo_step_s": round(python_s, 3),
            "siftservo_run_times_s": [round(t, 3) for t in run_times],
            "python_times_s": [round(t, 3) for t in python_times],
            "python_overhead": round(python_s / run_s - 1.0, 3),
        }, indent=2))
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
