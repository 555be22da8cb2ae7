"""Type stubs of the Rust extension. Use the documented wrappers in ``splashlab`` instead."""

from typing import List, Optional, Tuple

import numpy as np
import numpy.typing as npt

class Video:
    def __init__(self, path: str) -> None: ...
    def __len__(self) -> int: ...
    def info_json(self) -> str: ...
    def frame(self, index: int) -> npt.NDArray[np.uint16]: ...
    def frames(self, indices: List[int]) -> npt.NDArray[np.uint16]: ...
    def times_s(self) -> Optional[npt.NDArray[np.float64]]: ...

def analyze(
    video: "Video | str",
    view: str,
    scale_um_per_px: float,
    fps: Optional[float] = None,
    plate_row: Optional[int] = None,
    threshold: Optional[float] = None,
    centroid: str = "area",
    roi: Optional[str] = None,
    background: Optional[str] = None,
    background_frames: Optional[str] = None,
    overlay_every: int = 10,
    particle: Optional[str] = None,
    liquid: Optional[str] = None,
    phi: float = 0.59,
    drop_radius_m: Optional[float] = None,
    materials: Optional[str] = None,
    out: Optional[str] = None,
) -> Tuple[str, str, str, Optional[str]]: ...
def numbers(
    impact_speed_m_s: float,
    particle: Optional[str] = None,
    liquid: Optional[str] = None,
    beta: float = 1.0,
    phi: float = 0.59,
    youngs_pa: Optional[float] = None,
    radius_m: Optional[float] = None,
    density_kg_m3: Optional[float] = None,
    viscosity_pa_s: Optional[float] = None,
    surface_tension_n_m: Optional[float] = None,
    materials: Optional[str] = None,
) -> str: ...
def check(
    scene_path: Optional[str] = None,
    scene_text: Optional[str] = None,
    set: List[str] = ...,
    materials: Optional[str] = None,
    allow_huge: bool = False,
) -> str: ...
def simulate(
    scene_path: Optional[str] = None,
    scene_text: Optional[str] = None,
    set: List[str] = ...,
    threads: Optional[int] = None,
    out: Optional[str] = None,
    seed: Optional[int] = None,
    materials: Optional[str] = None,
    allow_huge: bool = False,
    snapshot_times: Optional[str] = None,
    render: Optional[str] = None,
    render_fps: float = 6200.0,
    render_um_per_px: float = 20.0,
    render_file: str = "render.cine",
) -> Tuple[
    str,
    str,
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    npt.NDArray[np.float64],
    Optional[str],
]: ...
