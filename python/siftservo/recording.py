"""Reading episode recordings (docs/outputs.md, "Recordings").

A recording is a folder written by ``siftservo run --record DIR`` or by
``siftservo.Episode(..., record=DIR)``: one ``episode_NNNN/`` folder per episode with
``meta.json``, ``steps.csv`` (one row per servo step), ``matches.csv`` and ``frames/``.
"""
import csv
import json
import os

import numpy as np

__all__ = ["load_recording"]

_POSE = ["x_wc_%d%d" % (r, c) for r in range(4) for c in range(4)]
_TWIST = ["v_x", "v_y", "v_z", "w_x", "w_y", "w_z"]
_TASK = ["task_x_mm", "task_y_mm", "task_z_mm", "task_alpha_deg", "task_beta_deg", "task_gamma_deg"]


def _read_episode(folder, frames):
    from . import _siftservo

    with open(os.path.join(folder, "meta.json"), encoding="utf-8") as f:
        meta = json.load(f)
    with open(os.path.join(folder, "steps.csv"), newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    n = len(rows)

    def column(name, dtype=float):
        return np.array([dtype(r[name]) for r in rows], dtype=dtype).reshape(n)

    def block(names):
        return np.array([[float(r[k]) for k in names] for r in rows], dtype=float).reshape(n, len(names))

    episode = {
        "name": os.path.basename(folder),
        "meta": meta,
        "index": column("index", int),
        "target": [r["target"] for r in rows],
        "step": column("step", int),
        "time": column("time"),
        "X_WC": block(_POSE).reshape(n, 4, 4),
        "twist": block(_TWIST),
        "detected": column("detected", int),
        "matched": column("matched", int),
        "used": column("used", int),
        "residual_mm": column("residual_mm"),
        "residual_deg": column("residual_deg"),
        "task_error": block(_TASK),
        "status": [r["status"] for r in rows],
        "frame_files": [os.path.join(folder, r["frame"]) for r in rows],
    }
    per_step = [[] for _ in range(n)]
    with open(os.path.join(folder, "matches.csv"), newline="", encoding="utf-8") as f:
        for r in csv.DictReader(f):
            k = int(r["index"])
            if 0 <= k < n:
                per_step[k].append([float(r[c]) for c in ("reference", "current", "u", "v", "u_ref", "v_ref")])
    episode["matches"] = [np.array(m, dtype=float).reshape(len(m), 6) for m in per_step]
    if frames:
        images = [_siftservo._read_image(p) for p in episode["frame_files"]]
        episode["frames"] = np.stack(images) if images else np.zeros((0, 0, 0, 3), dtype=np.uint8)
    return episode


def load_recording(path, frames=True):
    """Reads a recording folder back as numpy arrays: a list of episodes in their order.

    Each episode is a dict: name, meta (meta.json: scenario, seed, randomized, success, targets),
    and one entry per servo step (N rows): index, target, step, time [s], X_WC (N, 4, 4), twist
    (N, 6) commanded [m/s, rad/s], detected, matched, used, residual_mm, residual_deg,
    task_error (N, 6) [mm, deg] (ground truth), status, frame_files, matches (a list of N
    arrays (M_k, 6): reference index, current index, u, v, u_ref, v_ref in pixels) and, unless
    frames=False, frames (N, H, W, 3) uint8 BGR.
    """
    path = os.fspath(path)
    if not os.path.isdir(path):
        raise FileNotFoundError("%s: not a recording folder" % path)
    names = sorted(d for d in os.listdir(path) if d.startswith("episode_") and os.path.isdir(os.path.join(path, d)))
    return [_read_episode(os.path.join(path, d), frames) for d in names]
