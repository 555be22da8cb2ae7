"""splashlab: dense-suspension droplet impacts from high-speed video and particle simulation.

The Rust library behind the ``splashlab`` command, for notebooks:

- ``open_video(path)``: a recording (``.cine``, TIFF stack, GIF, folder of images) as a
  sequence of ``uint16`` numpy frames, with ``.info`` and ``.times_s``;
- ``analyze(path_or_video, view="side", scale_um_per_px=...)``: the command's analysis, the
  summary as a dict and the per-frame and ejecta tables as numpy columns (or DataFrames);
- ``numbers(particle="P2", liquid="water", impact_speed_m_s=1.0)``: planning numbers;
- ``check(scene)``, ``simulate(scene, set={...}, seed=...)``: resolve and run a scene.

Bad input raises ``InputError`` (a ``ValueError``) with the library's message, which names the
file and the field; other failures raise ``SplashlabError``.
"""

from .analysis import AnalysisResult, analyze
from .errors import InputError, SplashlabError
from .planning import numbers
from .simulation import SimulationResult, check, simulate
from .video import Video, open_video

__version__ = "0.1.0"

__all__ = [
    "AnalysisResult",
    "InputError",
    "SimulationResult",
    "SplashlabError",
    "Video",
    "analyze",
    "check",
    "numbers",
    "open_video",
    "simulate",
]
