"""The cell table of a periodic run as a LAMMPS-family input prints it: one row per output
step, ``step lx ly lz pxx pyy pzz`` (the box's lengths after the step and the diagonal of the
pressure its servo acted on, compression positive), ``#`` lines being comments
(docs/contracts.md#periodic-cell)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import ParseError
from ..trajectory import CELL_COLUMNS

#: How a LAMMPS-family input deforms its periodic box under the servo (native parameters of
#: LAMMPS and LIGGGHTS, docs/engines.md#lammps-periodic-box).
FIX_DEFORM_SERVO = ("fix deform 1 x/y/z variable remap x: at the end of every step each length "
                    "becomes L (1 + rate dt), rate = clip(g (p - p*)/p*, +-rate_max)")


def read_cell_table(path: Path, dt_s: float, evidence: dict) -> pd.DataFrame:
    """The rows of ``path`` as the standard cell table (``t_s`` = step × dt); a missing,
    unreadable or empty file is a :class:`ParseError` naming it (``evidence``: the error's
    engine, run directory and output tail)."""
    path = Path(path)
    if not path.exists():
        raise ParseError(f"{path.name} missing (the periodic cell's table)", **evidence)
    try:
        rows = np.array([line.split() for line in path.read_text().splitlines()
                         if line.strip() and not line.startswith("#")], dtype=float)
    except ValueError as exc:
        raise ParseError(f"{path.name} is unreadable: {exc}", **evidence) from exc
    if rows.ndim != 2 or rows.shape[0] == 0 or rows.shape[1] != len(CELL_COLUMNS):
        raise ParseError(f"{path.name} holds no rows of {len(CELL_COLUMNS)} columns "
                         "(step, lx, ly, lz, pxx, pyy, pzz)", **evidence)
    return pd.DataFrame({"t_s": np.rint(rows[:, 0]) * dt_s,
                         **{name: rows[:, k] for k, name in enumerate(CELL_COLUMNS[1:], 1)}})


def lengths_by_step(cell: pd.DataFrame, dt_s: float) -> dict[int, tuple[float, float, float]]:
    """The cell's (L_x, L_y, L_z) at each step of the table (step = round(t_s / dt))."""
    return {round(t / dt_s): (lx, ly, lz) for t, lx, ly, lz in
            cell[["t_s", "lx_m", "ly_m", "lz_m"]].itertuples(index=False)}


__all__ = ["FIX_DEFORM_SERVO", "lengths_by_step", "read_cell_table"]
