#!/usr/bin/env python3
"""scripts/convergence-report on two hand-written runs: a target within twice its tolerances, one
beyond them (0.3 deg against 0.1), one that did not converge (not counted) and one with the grasp
stop (counted apart)."""
import json
import subprocess
import sys
import tempfile
from pathlib import Path

script = Path(sys.argv[1])


def target(name, converged, mm, deg, capture=False):
    t = {"name": name, "converged": converged,
         "final_true_task_error": {"x_mm": mm, "y_mm": 0.0, "z_mm": -0.01, "alpha_deg": 0.0, "beta_deg": deg,
                                   "gamma_deg": 0.0}}
    if capture:
        t["stop"] = {"mode": "capture"}
    return t


with tempfile.TemporaryDirectory() as d:
    a, b = Path(d) / "a" / "new", Path(d) / "b"
    a.mkdir(parents=True)
    b.mkdir()
    (a / "summary.json").write_text(json.dumps({"tolerances": {"translation_mm": 0.25, "rotation_deg": 0.1},
                                                 "targets": [target("tea", True, 0.45, 0.05),
                                                             target("book", False, 9.0, 9.0)]}))
    (b / "summary.json").write_text(json.dumps({"targets": [target("cereal", True, -0.1, 0.3),
                                                            target("can", True, 3.0, 2.0, capture=True)]}))
    out = subprocess.run([sys.executable, str(script), str(a), str(b)], capture_output=True, text=True, check=True).stdout
    assert "| a | tea | 0.45 / 0.05 | 0.25 / 0.1 | yes |" in out, out
    assert "| b | cereal | 0.10 / 0.30 | 0.25 / 0.1 | NO |" in out, out
    assert "book" not in out, out
    assert "precision stop: 1 of 2 converged targets within twice the tolerances in truth (50.0 %)" in out, out
    assert "grasp stop: 1 converged targets" in out, out
    empty = subprocess.run([sys.executable, str(script), str(Path(d) / "none")], capture_output=True, text=True)
    assert empty.returncode == 2, empty
print("ok")
