"""The example of python/README.md, run as it stands in a fresh folder."""

from __future__ import annotations

import importlib.util
import os
import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


def python_blocks():
    return re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)


def test_the_example_runs(tmp_path, monkeypatch, capsys):
    blocks = python_blocks()
    assert len(blocks) == 2, "the README's example: the analysis block and the plotting block"
    analysis, plotting = blocks
    assert "matplotlib" not in analysis and "matplotlib" in plotting
    monkeypatch.chdir(tmp_path)
    namespace = {"__name__": "readme_example"}
    exec(compile(analysis, f"{README}:analysis", "exec"), namespace)
    result, run = namespace["result"], namespace["run"]
    # The film was analysed: the drop was followed and its impact found.
    assert result.summary["impact_frame"] is not None
    assert result.summary["frames"] == len(namespace["video"]) > 20
    assert run.summary["particles"] > 10 and (tmp_path / "bounce" / "render.cine").exists()
    assert "We_p = " in capsys.readouterr().out
    if importlib.util.find_spec("matplotlib") is None:
        pytest.skip("matplotlib is not installed: the README's plotting block was not run (the rest was)")
    exec(compile(plotting, f"{README}:plotting", "exec"), namespace)
    for png in ["height.png", "restored_energy.png"]:
        assert (tmp_path / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", png
        assert os.path.getsize(tmp_path / png) > 5000, png
