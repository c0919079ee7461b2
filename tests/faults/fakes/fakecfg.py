"""Helpers for tests that use the fake engine: a workbench TOML profile whose LAMMPS
executable is ``fake_lammps.py`` (loaded by path from the conftests of tests/faults and
tests/runner)."""

from __future__ import annotations

import json
from pathlib import Path

FAKES = Path(__file__).resolve().parent
FAKE_LAMMPS = FAKES / "fake_lammps.py"


def real_lmp() -> str | None:
    from workbench.engines.lammps import LammpsEngine

    return LammpsEngine().executable()


def toml_string(value: str) -> str:
    return json.dumps(value)  # a JSON string is a valid TOML basic string


def write_fake_config(path: Path, *, mode: str | None = None, plan: dict | None = None,
                      plan_file: Path | None = None,
                      extra_env: dict[str, str] | None = None) -> Path:
    """A workbench config whose [engines.lammps] executable is the fake (``plan_file``: the plan
    is read from that file at every run, so it can change while the config stays the same)."""
    env = {"FAKE_REAL": real_lmp() or "lmp"}
    if mode:
        env["FAKE_MODE"] = mode
    if plan and plan_file is None:
        env["FAKE_PLAN"] = json.dumps(plan)
    if plan_file is not None:
        Path(plan_file).write_text(json.dumps(plan or {}))
        env["FAKE_PLAN_FILE"] = str(plan_file)
    env.update(extra_env or {})
    body = ", ".join(f"{k} = {toml_string(v)}" for k, v in env.items())
    path.write_text(f"[engines.lammps]\nexecutable = {toml_string(str(FAKE_LAMMPS))}\n"
                    f"env = {{ {body} }}\n")
    return path


def summary_runs(out: Path) -> dict[tuple[str, str, str], dict]:
    """The runs of OUT/summary.json by (case, variant, engine)."""
    data = json.loads((Path(out) / "summary.json").read_text())
    return {(r["case"], r["variant"], r["engine"]): r for r in data["runs"]}


def run_files(out: Path) -> list[Path]:
    return sorted((Path(out) / "runs").glob("*/run.json"))
