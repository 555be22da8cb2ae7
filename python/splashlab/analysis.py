"""``splashlab analyze`` from Python: one recording to its summary and its per-frame and
ejecta tables, the same numbers ``summary.json``, ``frames.csv`` and ``ejecta.csv`` hold."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Dict, Optional, Sequence, Tuple, Union

from . import _native
from .tables import Columns, columns_from_csv, dataframe
from .video import PathLike, Video


@dataclass
class AnalysisResult:
    """What the analysis found.

    - ``summary``: ``summary.json`` as a dict (impact frame and speed, max rise, E_p/E_k,
      bounced, splashed, ejected count, the settings used, warnings);
    - ``frames``: ``frames.csv`` as columns (``frame``, ``time_s``, ``com_x_px``, ``com_y_px``,
      ``height_m``, ``rise_m``, ...), one value per frame;
    - ``ejecta``: ``ejecta.csv`` as columns, one value per tracked fragment;
    - ``out``: the folder written (``analyze(..., out=...)``), else None.

    ``frames_df()`` and ``ejecta_df()`` give the tables as pandas DataFrames (pandas needed).
    """

    summary: Dict[str, Any]
    frames: Columns
    ejecta: Columns
    out: Optional[Path] = None

    def frames_df(self):
        """The per-frame table as a pandas DataFrame."""
        return dataframe(self.frames, "frames")

    def ejecta_df(self):
        """The ejecta table as a pandas DataFrame."""
        return dataframe(self.ejecta, "ejecta")


def _frame_range(value: Union[None, str, range, Tuple[int, int]]) -> Optional[str]:
    if value is None or isinstance(value, str):
        return value
    if isinstance(value, range):
        if value.step != 1:
            raise ValueError(f"background_frames: {value}: expected a range with step 1")
        return f"{value.start}..{value.stop}"
    a, b = value
    return f"{int(a)}..{int(b)}"


def _roi(value: Union[None, str, Sequence[int]]) -> Optional[str]:
    if value is None or isinstance(value, str):
        return value
    return ",".join(str(int(v)) for v in value)


def analyze(
    video: Union[PathLike, Video],
    view: str = "side",
    scale_um_per_px: Optional[float] = None,
    fps: Optional[float] = None,
    *,
    plate_row: Optional[int] = None,
    threshold: Optional[float] = None,
    centroid: str = "area",
    roi: Union[None, str, Sequence[int]] = None,
    background: Optional[PathLike] = None,
    background_frames: Union[None, str, range, Tuple[int, int]] = None,
    particle: Optional[str] = None,
    liquid: Optional[str] = None,
    phi: float = 0.59,
    drop_radius_m: Optional[float] = None,
    materials: Optional[PathLike] = None,
    out: Optional[PathLike] = None,
    overlay_every: int = 10,
) -> AnalysisResult:
    """Analyse one impact recording, as ``splashlab analyze`` does.

    Parameters are the command's options:

    - ``video``: a path (``.cine``, TIFF stack, GIF, folder of images) or an open ``Video``;
    - ``view``: ``"side"`` (gives the bounce: h(t), E_p/E_k) or ``"bottom"`` (the splash);
    - ``scale_um_per_px``: object-space scale in µm per pixel (required: files do not carry it);
    - ``fps``: frame rate (frames/s) over the file's; needed when the file has none;
    - ``plate_row``: side views, the first image row of the plate (found from the background
      if not given);
    - ``threshold``: relative darkness in (0, 1) that makes a pixel part of an object
      (default: Otsu's method);
    - ``centroid``: ``"area"`` or ``"intensity"`` weighting of the centre of mass;
    - ``roi``: ``(x0, y0, x1, y1)`` in pixels (ends excluded) or ``"X0,Y0,X1,Y1"``;
    - ``background``: an image (or a recording) of the empty scene; or ``background_frames``:
      frames ``(a, b)``, ``range(a, b)`` or ``"A..B"`` of the recording known to be empty;
    - ``particle``, ``liquid``, ``phi``, ``drop_radius_m``: the droplet's material, for its
      potential energy; ``materials``: a materials file laid over the shipped one;
    - ``out``: also write the command's folder (frames.csv, ejecta.csv, summary.json,
      overlays, height.svg, review.html), replaced whole; ``overlay_every``: an overlay PNG
      every N frames there (0: only at the events).

    Raises ``splashlab.InputError`` (a ``ValueError``) on bad input, naming the file and field
    or the argument.
    """
    if scale_um_per_px is None:
        from .errors import InputError

        raise InputError("scale_um_per_px: give the object-space scale (µm per pixel); the file does not carry it")
    source = video._native if isinstance(video, Video) else os.fspath(video)
    summary, frames, ejecta, written = _native.analyze(
        source,
        view,
        float(scale_um_per_px),
        fps=fps,
        plate_row=plate_row,
        threshold=threshold,
        centroid=centroid,
        roi=_roi(roi),
        background=None if background is None else os.fspath(background),
        background_frames=_frame_range(background_frames),
        overlay_every=overlay_every,
        particle=particle,
        liquid=liquid,
        phi=phi,
        drop_radius_m=drop_radius_m,
        materials=None if materials is None else os.fspath(materials),
        out=None if out is None else os.fspath(out),
    )
    return AnalysisResult(
        summary=json.loads(summary),
        frames=columns_from_csv(frames),
        ejecta=columns_from_csv(ejecta),
        out=None if written is None else Path(written),
    )


__all__ = ["AnalysisResult", "analyze"]
