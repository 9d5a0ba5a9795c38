"""Load a stampd recording (format ``stampd-recording/1``) into pandas DataFrames.

    import recording
    rec = recording.load("REC")
    rec.cycles[["seconds", "ch1", "x_est", "v_est", "u"]]
    rec.edges[rec.edges.ch == 1][["seconds", "count", "position"]]
    rec.cycles[rec.cycles.flag_clamped]

What it adds to the CSV files (recording/FORMAT.md is the format):

- ``seconds``: ``t / clock_hz`` (``t``, device ticks, stays: it is exact, seconds are not);
- ``edges.position``: where the transition lies, by the direction rule: ``count - 0.5``
  when the channel moved up into ``count``, ``count + 0.5`` when it moved down, the
  direction from the previous row of the same channel; NaN for each channel's first row,
  a row marked ``gap`` (transitions were lost before it) and where two rows carry the same
  count (skip mode): there the direction is unknown;
- ``estimate_flags`` instead of ``flags`` (``DataFrame.flags`` is a pandas attribute), and
  one boolean column ``flag_<name>`` per flag (names in ``stampd.FLAGS``);
- ``analog``: ``analog.csv`` when the recording has one, else None;
- ``meta``: ``meta.toml`` as a dict (the writer's free keys under ``meta["source"]``).
"""

import os
import tomllib
from dataclasses import dataclass
from typing import Optional

import numpy as np
import pandas as pd

from stampd import FLAGS

FORMAT = "stampd-recording/1"


@dataclass
class Recording:
    """A loaded recording: ``meta.toml`` and the three tables."""

    meta: dict
    cycles: pd.DataFrame
    edges: pd.DataFrame
    analog: Optional[pd.DataFrame]


def edge_positions(edges):
    """The direction rule on ``edges`` (columns ``ch``, ``count``, optional ``gap``, in file
    order)."""
    previous = edges.groupby("ch")["count"].shift(1)
    step = edges["count"] - previous
    position = np.where(step > 0, edges["count"] - 0.5, np.where(step < 0, edges["count"] + 0.5, np.nan))
    if "gap" in edges:
        position = np.where(edges["gap"].fillna(0).astype(int) == 1, np.nan, position)
    return pd.Series(position, index=edges.index, name="position")


def _decode_flags(cycles):
    if "flags" not in cycles:
        return cycles
    cycles = cycles.rename(columns={"flags": "estimate_flags"})
    bits = cycles["estimate_flags"].fillna(0).astype("uint32")
    for name, bit in FLAGS.items():
        cycles["flag_" + name] = (bits & bit) != 0
    return cycles


def load(path):
    """Reads the recording directory ``path``. Raises ValueError when it is not one."""
    with open(os.path.join(path, "meta.toml"), "rb") as f:
        meta = tomllib.load(f)
    if meta.get("format") != FORMAT:
        raise ValueError(f"{path}/meta.toml: format is {meta.get('format')!r}, not {FORMAT!r}")
    clock_hz = float(meta["clock_hz"])

    # Nullable integer columns: an empty cell (no reference, no command) stays missing.
    integers = {"cycle": "UInt64", "t": "UInt64", "ch1": "Int64", "ch2": "Int64", "flags": "UInt32", "lost": "UInt64"}
    cycles = pd.read_csv(os.path.join(path, "cycles.csv"), dtype=integers)
    cycles.insert(cycles.columns.get_loc("t") + 1, "seconds", cycles["t"].astype(float) / clock_hz)
    cycles = _decode_flags(cycles)

    edges = pd.read_csv(
        os.path.join(path, "edges.csv"), dtype={"t": "uint64", "ch": "uint8", "count": "int64", "gap": "UInt8"}
    )
    edges.insert(edges.columns.get_loc("t") + 1, "seconds", edges["t"] / clock_hz)
    edges["position"] = edge_positions(edges)

    analog_path = os.path.join(path, "analog.csv")
    analog = None
    if os.path.exists(analog_path):
        analog = pd.read_csv(analog_path, dtype={"cycle": "uint64", "t": "uint64"})
        analog.insert(analog.columns.get_loc("t") + 1, "seconds", analog["t"] / clock_hz)
    return Recording(meta=meta, cycles=cycles, edges=edges, analog=analog)
