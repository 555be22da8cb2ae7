"""``splashlab numbers`` from Python: dimensionless numbers and time scales to plan an
experiment or a simulation."""

from __future__ import annotations

import json
import os
import warnings
from typing import Any, Dict, Optional

from . import _native
from .errors import InputError
from .video import PathLike


def numbers(
    particle: Optional[str] = None,
    liquid: Optional[str] = None,
    impact_speed_m_s: Optional[float] = None,
    beta: Optional[float] = None,
    *,
    speed_m_s: Optional[float] = None,
    phi: float = 0.59,
    youngs_pa: Optional[float] = None,
    radius_m: Optional[float] = None,
    density_kg_m3: Optional[float] = None,
    viscosity_pa_s: Optional[float] = None,
    surface_tension_n_m: Optional[float] = None,
    materials: Optional[PathLike] = None,
) -> Dict[str, Any]:
    """What ``splashlab numbers --json`` prints, as a dict.

    - ``particle``: a particle type of the materials (``"P1"``, ``"P2"``, ``"P3"`` or a user's);
      ``liquid``: a liquid (``"water"``, ``"glycerol-85wt"``, ``"silicone-oil-1055"``, ...);
    - ``impact_speed_m_s``: impact speed U (m/s), required (``speed_m_s``, its old name, is
      still taken, with a ``DeprecationWarning``);
    - ``beta``: wall-drag factor in [0, 1] for the wall Stokes number (None: 1);
    - ``phi``: packing fraction; ``youngs_pa``: Young's modulus for the contact time (default:
      the particle's simulation modulus); ``radius_m``, ``density_kg_m3``, ``viscosity_pa_s``,
      ``surface_tension_n_m``: instead of, or over, the particle's and the liquid's values;
    - ``materials``: a materials file laid over the shipped one.

    The dict holds the particle Weber number ``particle_weber``, the Stokes numbers ``stokes``
    and ``wall_stokes``, the bouncing bounds, the Hertz contact's peak overlap and time, the
    lubrication time constant, the time steps and what limits them (SI units, in the names).
    """
    if speed_m_s is not None:
        if impact_speed_m_s is not None:
            raise InputError("speed_m_s: is the old name of impact_speed_m_s, also given: keep only impact_speed_m_s")
        warnings.warn("speed_m_s is an old name: read as impact_speed_m_s", DeprecationWarning, stacklevel=2)
        impact_speed_m_s = speed_m_s
    if impact_speed_m_s is None:
        raise InputError("impact_speed_m_s: give the impact speed (m/s)")
    text = _native.numbers(
        float(impact_speed_m_s),
        particle=particle,
        liquid=liquid,
        beta=1.0 if beta is None else float(beta),
        phi=phi,
        youngs_pa=youngs_pa,
        radius_m=radius_m,
        density_kg_m3=density_kg_m3,
        viscosity_pa_s=viscosity_pa_s,
        surface_tension_n_m=surface_tension_n_m,
        materials=None if materials is None else os.fspath(materials),
    )
    return json.loads(text)


__all__ = ["numbers"]
