"""docs/PYTHON.md's walk-through and examples/numpy_to_wall.py run as they are written."""

import os
import re
import subprocess
import sys

import numpy as np

ROOT = os.path.join(os.path.dirname(__file__), "..", "..", "..")


def test_the_walk_through_in_python_md_runs(tmp, monkeypatch):
    with open(os.path.join(ROOT, "docs", "PYTHON.md")) as f:
        text = f.read()
    block = re.search(r"## A walk-through.*?```python\n(.*?)```", text, re.S).group(1)
    try:
        import matplotlib
        matplotlib.use("Agg")  # plt.show() draws nothing, and needs no display
    except ImportError:  # not needed by voxwall: the walk-through stops before it
        block = block[:block.index("import matplotlib")]
    monkeypatch.chdir(tmp)
    scope = {}
    exec(compile(block, "docs/PYTHON.md", "exec"), scope)
    assert scope["image"].shape == (400, 640, 4) and scope["image"][..., :3].max() > 0
    assert scope["quarter"].shape == (24, 32, 40) and scope["roi"].shape == (24, 32, 40)
    assert os.listdir(tmp) == ["ball.store"]


def test_the_example_script_runs(tmp):
    r = subprocess.run([sys.executable, os.path.join(ROOT, "examples", "numpy_to_wall.py"),
                        str(tmp / "out")], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "level 0: (96, 128, 160)" in r.stdout, r.stdout
    out = sorted(os.listdir(tmp / "out"))
    if "ball.png" in out:
        assert out == ["ball.png", "ball.store"]
    else:
        assert out == ["ball-640x400.rgba", "ball.store"]
        image = np.fromfile(tmp / "out" / "ball-640x400.rgba", np.uint8).reshape(400, 640, 4)
        assert image[..., :3].max() > 0 and (image[..., 3] == 255).any()
