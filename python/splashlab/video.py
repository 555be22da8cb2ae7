"""Recordings as numpy arrays, read by the library's own readers (pims-like).

``open_video`` takes whatever ``splashlab info`` and ``splashlab convert`` take: a Phantom
``.cine`` file (16-bit, or packed 10-bit linearised to 12 bits), a multi-page TIFF stack, a GIF
animation, or a folder of numbered PNG/TIFF/BMP/JPEG images (with its ``video.json``, or a
Photron ``.cih``/``.cihx`` beside it).
"""

from __future__ import annotations

import json
import os
from typing import Any, Dict, Iterator, Optional, Sequence, Tuple, Union, overload

import numpy as np

from . import _native

PathLike = Union[str, "os.PathLike[str]"]


class Video(Sequence[np.ndarray]):
    """An open recording: frames as ``uint16`` arrays (rows × columns), the reader's own values.

    - ``len(video)``: number of frames;
    - ``video[i]``: frame ``i`` (negative indices count from the end);
    - ``video[a:b:c]`` or ``video[[i, j, ...]]``: frames stacked as frames × rows × columns;
    - ``for frame in video``: frames one at a time (only one in memory at once);
    - ``video.info``: what ``splashlab info --json`` prints (size, bit depth, rate, levels,
      where each value came from, the format's header);
    - ``video.times_s``: every frame's time in seconds after the trigger (None when the file
      records neither a frame rate nor frame times); ``video.frame_rate``: frames/s or None.

    Values are those the reader gives ``splashlab analyze``: ``info["bit_depth"]`` useful bits
    in each value, not scaled to 16 bits (``splashlab convert --normalize`` does that).
    """

    def __init__(self, path: PathLike) -> None:
        self.path = os.fspath(path)
        self._native = _native.Video(self.path)
        self._info: Optional[Dict[str, Any]] = None
        self._times: Optional[np.ndarray] = None

    @property
    def info(self) -> Dict[str, Any]:
        """What ``splashlab info --json`` prints for this recording, as a dict."""
        if self._info is None:
            self._info = json.loads(self._native.info_json())
        return dict(self._info)

    @property
    def frame_shape(self) -> Tuple[int, int]:
        """(rows, columns) of every frame."""
        i = self.info
        return (i["height"], i["width"])

    @property
    def pixel_type(self) -> type:
        """The frames' dtype: always ``numpy.uint16``."""
        return np.uint16

    @property
    def frame_rate(self) -> Optional[float]:
        """Frames per second, when the file says so."""
        return self.info["fps"]

    @property
    def times_s(self) -> Optional[np.ndarray]:
        """Every frame's time (s after the trigger): the file's own frame times where it has
        them, else frame number / rate; None when the file records neither."""
        if self._times is None:
            self._times = self._native.times_s()
        return None if self._times is None else self._times.copy()

    def __len__(self) -> int:
        return len(self._native)

    def _index(self, i: int) -> int:
        n = len(self)
        k = int(i)
        if k < 0:
            k += n
        if not 0 <= k < n:
            raise IndexError(f"frame {i}: the video has frames 0..{n}")
        return k

    def get_frame(self, i: int) -> np.ndarray:
        """Frame ``i`` (0-based) as rows × columns of ``uint16``."""
        return self._native.frame(self._index(i))

    @overload
    def __getitem__(self, key: int) -> np.ndarray: ...
    @overload
    def __getitem__(self, key: slice) -> np.ndarray: ...
    def __getitem__(self, key: Any) -> np.ndarray:
        if isinstance(key, (int, np.integer)):
            return self.get_frame(int(key))
        if isinstance(key, slice):
            indices = list(range(*key.indices(len(self))))
        else:
            indices = [self._index(k) for k in np.asarray(key, dtype=np.int64).ravel()]
        if not indices:
            rows, cols = self.frame_shape
            return np.empty((0, rows, cols), dtype=np.uint16)
        return self._native.frames(indices)

    def __iter__(self) -> Iterator[np.ndarray]:
        for k in range(len(self)):
            yield self._native.frame(k)

    def __enter__(self) -> "Video":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Close the file (also done when the object is garbage-collected)."""
        self._native = _Closed(self.path)

    def __repr__(self) -> str:
        i = self.info
        rate = f"{i['fps']} frames/s" if i["fps"] else "no frame rate"
        return (
            f"<splashlab.Video {self.path!r}: {i['format']}, {len(self)} frames of "
            f"{i['width']}×{i['height']} px, {i['bit_depth']} bits, {rate}>"
        )


class _Closed:
    """Stands for the reader once the video is closed: every use says so."""

    def __init__(self, path: str) -> None:
        self._path = path

    def __getattr__(self, name: str) -> Any:
        raise ValueError(f"{self._path}: the video is closed")

    def __len__(self) -> int:
        raise ValueError(f"{self._path}: the video is closed")


def open_video(path: PathLike) -> Video:
    """Open a recording (``.cine``, TIFF stack, GIF, folder of numbered images).

    Raises ``splashlab.InputError`` (a ``ValueError``) naming the file and the byte offset or
    field when the file is not what its name or first bytes say, or cannot be read.
    """
    return Video(path)


__all__ = ["Video", "open_video"]
