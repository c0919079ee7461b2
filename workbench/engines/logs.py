"""Reading the timing lines of LAMMPS-family logs (LIGGGHTS and LAMMPS print the same ones)."""

from __future__ import annotations

import re
from pathlib import Path


def log_text(path: Path) -> str:
    return path.read_text(errors="replace") if path.exists() else ""


def loop_and_output_time(log: str) -> tuple[float | None, float]:
    """("Loop time of X" summed over the log's runs, output time of the timing breakdown)."""
    loops = re.findall(r"^Loop time of (\S+) on \d+ procs", log, re.MULTILINE)
    if not loops:
        return None, 0.0
    # LAMMPS: "Output  | min | avg | max | ..."; LIGGGHTS: "Outpt time (%) = X (pct)"
    outputs = [float(m) for m in re.findall(r"^Output\s*\|\s*\S+\s*\|\s*(\S+)", log,
                                            re.MULTILINE)]
    outputs += [float(m) for m in re.findall(r"^Outpt time \(%\) = (\S+)", log, re.MULTILINE)]
    return sum(float(x) for x in loops), sum(outputs)


def stepping_time_from_log(path: Path) -> tuple[float | None, str]:
    """(the log's Loop time minus its output time, how it was measured): the stepping alone."""
    loop, output = loop_and_output_time(log_text(path))
    if loop is None:
        return None, f"no 'Loop time' line in {path.name}"
    return loop - output, f"{path.name}: Loop time {loop:.6g} s minus output {output:.3g} s"
