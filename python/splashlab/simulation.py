"""``splashlab check`` and ``splashlab simulate`` from Python.

A scene is a path to a scene file (``data/scenes/*.toml``) or the TOML text itself. Overrides
are given as ``set={"liquid.viscosity_pa_s": 0.5}`` (or a list of ``"key=value"`` strings), as
``--set`` takes them.
"""

from __future__ import annotations

import json
import math
import os
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, List, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _native
from .tables import Columns, columns_from_csv, dataframe
from .video import PathLike

Scene = Union[str, "os.PathLike[str]"]
Overrides = Union[None, Mapping[str, Any], Sequence[str]]


def _scene_args(scene: Scene) -> Tuple[Optional[str], Optional[str]]:
    """(path, None) for a file, (None, text) for TOML text: a str with a line break or an
    ``=`` is text, any other str or path-like a file."""
    if isinstance(scene, str) and ("\n" in scene or "=" in scene):
        return None, scene
    return os.fspath(scene), None


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        f = float(v)
        if math.isnan(f):
            return "nan"
        if math.isinf(f):
            return "inf" if f > 0 else "-inf"
        return repr(f)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, Mapping):
        return "{" + ", ".join(f"{k} = {_toml_value(x)}" for k, x in v.items()) + "}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"set: {v!r} is not a TOML value (number, bool, str, list, dict)")


def _overrides(set: Overrides) -> List[str]:
    if set is None:
        return []
    if isinstance(set, Mapping):
        return [f"{k}={_toml_value(v)}" for k, v in set.items()]
    if isinstance(set, str):
        return [set]
    return [str(s) for s in set]


def check(
    scene: Scene,
    set: Overrides = None,
    *,
    materials: Optional[PathLike] = None,
    allow_huge: bool = False,
) -> Dict[str, Any]:
    """Validate a scene and return it resolved (what ``splashlab check --json`` prints):
    materials, dimensionless numbers, effects on and off with the reasons, the time step and
    what limits it. Raises ``splashlab.InputError`` naming the file and field on bad input."""
    path, text = _scene_args(scene)
    out = _native.check(
        scene_path=path,
        scene_text=text,
        set=_overrides(set),
        materials=None if materials is None else os.fspath(materials),
        allow_huge=allow_huge,
    )
    resolved = json.loads(out)
    _warn_old_names(resolved.get("notes", []))
    return resolved


def _warn_old_names(notes: Sequence[str]) -> None:
    """Fields given under an old name still load; say so, naming the new name."""
    for note in notes:
        warnings.warn(note, DeprecationWarning, stacklevel=3)


@dataclass
class SimulationResult:
    """A finished run.

    - ``summary``: ``summary.json`` as a dict (restored energy ratio, ejected count, splashed,
      bounced, the energy budget, steps, timings, seed, warnings; ``old_names``: fields the
      scene gave under an old name, also raised as ``DeprecationWarning``);
    - ``timeseries``: ``timeseries.csv`` as columns (``time_s``, ``com_z_m``, ``com_vz_m_s``,
      energies, ...);
    - ``positions_m``, ``velocities_m_s``: the particles at the end, N × 3 (x, y, z; the wall is
      the plane z = 0; y is 0 in 2D); ``radii_m``: N;
    - ``out``: the folder written (``simulate(..., out=...)``), else None.
    """

    summary: Dict[str, Any]
    timeseries: Columns
    positions_m: np.ndarray
    velocities_m_s: np.ndarray
    radii_m: np.ndarray
    out: Optional[Path] = None

    def timeseries_df(self):
        """The timeseries as a pandas DataFrame."""
        return dataframe(self.timeseries, "timeseries")


def simulate(
    scene: Scene,
    set: Overrides = None,
    threads: Optional[int] = None,
    out: Optional[PathLike] = None,
    seed: Optional[int] = None,
    *,
    materials: Optional[PathLike] = None,
    allow_huge: bool = False,
    snapshot_times: Optional[str] = None,
    render: Optional[str] = None,
    render_fps: float = 6200.0,
    render_um_per_px: float = 20.0,
    render_file: str = "render.cine",
) -> SimulationResult:
    """Run a scene, as ``splashlab simulate`` does, and return its results in memory.

    - ``set``: overrides by dotted path, ``{"liquid.viscosity_pa_s": 0.5}``;
    - ``threads``: worker threads (None: one per core); results are the same for any count;
    - ``out``: also write the command's folder (summary.json, timeseries.csv, scene.json,
      snapshots/), staged and swapped in whole when the run succeeded;
    - ``seed``: the packing's seed, over the scene's ``run.seed``;
    - ``materials``, ``allow_huge``, ``snapshot_times``, ``render``, ``render_fps``,
      ``render_um_per_px``, ``render_file``: the command's options of those names.

    The run releases the GIL. Ctrl-C (SIGINT) stops it within a fraction of a second and
    raises ``KeyboardInterrupt``, leaving ``out`` as it was.
    """
    path, text = _scene_args(scene)
    summary, series, positions, velocities, radii, written = _native.simulate(
        scene_path=path,
        scene_text=text,
        set=_overrides(set),
        threads=threads,
        out=None if out is None else os.fspath(out),
        seed=seed,
        materials=None if materials is None else os.fspath(materials),
        allow_huge=allow_huge,
        snapshot_times=snapshot_times,
        render=render,
        render_fps=render_fps,
        render_um_per_px=render_um_per_px,
        render_file=render_file,
    )
    summary = json.loads(summary)
    _warn_old_names(summary.get("old_names", []))
    return SimulationResult(
        summary=summary,
        timeseries=columns_from_csv(series),
        positions_m=positions,
        velocities_m_s=velocities,
        radii_m=radii,
        out=None if written is None else Path(written),
    )


__all__ = ["SimulationResult", "check", "simulate"]
