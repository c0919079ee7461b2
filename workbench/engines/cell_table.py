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

#: The file a LAMMPS-family input prints the cell table to.
CELL_FILE = "cell.txt"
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


def lengths_at(cell: pd.DataFrame, steps, dt_s: float, of: str, evidence: dict) -> np.ndarray:
    """The cell table's (L_x, L_y, L_z) at each of ``steps`` (len(steps), 3; step =
    round(t_s / dt)); a step the table lacks is a :class:`ParseError` naming ``of``, the output
    that has it."""
    at = {round(t / dt_s): (lx, ly, lz) for t, lx, ly, lz in
          cell[["t_s", "lx_m", "ly_m", "lz_m"]].itertuples(index=False)}
    missing = [int(s) for s in steps if int(s) not in at]
    if missing:
        raise ParseError(f"{CELL_FILE} has no row at step {missing[0]} of {of}", **evidence)
    return np.array([at[int(s)] for s in steps], dtype=float).reshape(-1, 3)


def servo_numbers(lengths_m, target_mean_stress_Pa: float, gain_1_s: float,
                  max_strain_rate_1_s: float, num) -> dict[str, object]:
    """The numbers of a LAMMPS-family servo block, each as the engine's ``num`` writes it: the
    initial lengths (fix deform's variable style takes the change from them), the target, the
    gain and the largest rate."""
    return {"lengths": [num(x) for x in lengths_m], "target": num(target_mean_stress_Pa),
            "gain": num(gain_1_s), "max_rate": num(max_strain_rate_1_s)}


__all__ = ["CELL_FILE", "FIX_DEFORM_SERVO", "lengths_at", "read_cell_table", "servo_numbers"]
