"""surge: Moore–Greitzer compressor surge, limit cycles and anti-surge control, from Rust.

The functions are the `surge` command line's, with its names and defaults (each keyword of
``control`` is the last part of a scenario key: ``gamma`` is ``controller.gamma``, ``tau_v`` is
``valve.tau``). Every run releases the GIL; arrays are numpy arrays; errors are
:class:`InvalidParameter`, :class:`ScenarioError`, :class:`MapError` (``ValueError``) or
:class:`SimulationError` (``RuntimeError``), with messages that name the field.

>>> import surge
>>> round(surge.surge_point(), 5)
0.43498
"""

from ._surge import (  # noqa: F401
    InvalidParameter,
    Map,
    MapError,
    Run,
    ScenarioError,
    SimulationError,
    __version__,
    control,
    limit_cycle,
    machine,
    run_scenario,
    simulate,
    stability_map,
    surge_point,
    trip_study,
)
from ._surge import sweep as _sweep

__all__ = [
    "InvalidParameter",
    "Map",
    "MapError",
    "Run",
    "ScenarioError",
    "SimulationError",
    "control",
    "limit_cycle",
    "machine",
    "run_scenario",
    "simulate",
    "stability_map",
    "surge_point",
    "trip_study",
    "sweep",
]


def sweep(base, grid, threads=0, frame=None):
    """Run ``base`` (TOML text or a scenario dict) over every combination of ``grid``
    (``{"controller.gamma": [1, 5], "disturbance.target": [0.3, 0.35]}``) in parallel.

    Returns a dict of numpy columns (``case``, each parameter, each metric, ``error``) — or a
    pandas ``DataFrame`` when pandas is installed (``frame=None``) or asked for (``frame=True``).
    """
    cols = _sweep(base, grid, threads)
    if frame is False:
        return cols
    try:
        import pandas as pd
    except ImportError:
        if frame:
            raise
        return cols
    return pd.DataFrame(cols)
