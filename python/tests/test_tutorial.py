"""The Python code blocks of docs/tutorial.md run as they stand, on a photo-like print and a
frame of it turned and seen closer."""
import contextlib
import io
import pathlib
import re

import cv2

from conftest import textured_print

TUTORIAL = pathlib.Path(__file__).resolve().parents[2] / "docs" / "tutorial.md"


def test_tutorial_python_blocks_run(tmp_path, monkeypatch):
    blocks = re.findall(r"```python\n(.*?)```", TUTORIAL.read_text(), re.S)
    assert blocks, "no Python block in " + str(TUTORIAL)
    reference = textured_print()
    cv2.imwrite(str(tmp_path / "REF.png"), reference)
    turned = cv2.warpAffine(reference, cv2.getRotationMatrix2D((159.5, 119.5), 8.0, 1.04), (320, 240), borderValue=128)
    cv2.imwrite(str(tmp_path / "frame.png"), turned)
    monkeypatch.chdir(tmp_path)
    output = io.StringIO()
    with contextlib.redirect_stdout(output):
        for block in blocks:
            exec(compile(block, str(TUTORIAL), "exec"), {})
    assert (tmp_path / "tea.model").is_file()
    assert re.search(r"^\d+ matches; coarse ok confident: (True|False)$", output.getvalue(), re.M), output.getvalue()
    assert "twist (m, rad per step, camera frame):" in output.getvalue()
