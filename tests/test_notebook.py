"""examples/quickstart.ipynb executes from a clean kernel and produces its figures and video."""

import os
import shutil
from pathlib import Path

import nbformat
from nbclient import NotebookClient

NOTEBOOK = Path(__file__).parents[1] / "examples" / "quickstart.ipynb"


def test_quickstart_notebook_runs_and_shows_figures_and_a_video(tmp_path, monkeypatch):
    """Without a system ffmpeg, mediapy.show_video found none: the package points mediapy at
    imageio-ffmpeg's. The notebook runs with every ffmpeg taken off PATH, as on a bare machine."""
    nb = nbformat.read(NOTEBOOK, as_version=4)
    assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code"), (
        "commit the notebook without outputs: CI makes them")
    monkeypatch.setenv("MUJOCO_GL", os.environ.get("MUJOCO_GL", "egl"))
    monkeypatch.setenv("PATH", os.pathsep.join(
        d for d in os.environ.get("PATH", "").split(os.pathsep) if d and not shutil.which("ffmpeg", path=d)))
    assert shutil.which("ffmpeg") is None
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    monkeypatch.setenv("TMPDIR", str(tmp))  # the kernel's temporary files
    work = tmp_path / "work"
    work.mkdir()
    NotebookClient(nb, timeout=600, kernel_name="python3",
                   resources={"metadata": {"path": str(work)}}).execute()  # raises on any error
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    figures = [o for o in outputs if "image/png" in o.get("data", {})]
    videos = [o for o in outputs if "data:video/mp4;base64," in o.get("data", {}).get("text/html", "")]
    text = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    assert len(figures) == 3 and len(videos) == 1
    for model in ("paper", "rolling", "mujoco"):
        assert f"{model:8s} final tilt" in text
    assert "converged" in text and not [o for o in outputs if o.output_type == "error"]
    assert not list(tmp.glob("spherebot-sweep-*"))  # the sweep's temporary folder is removed
