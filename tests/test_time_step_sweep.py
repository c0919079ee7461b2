"""Every dt_fraction below 1 gives a stable, correct run on every engine that supports the case
(docs/contracts.md "dt_s"): the time-step sweep of issue 10 on the real engines.

The three damped systems whose modes the critical step must count — a sticking sphere (the
tangential–rotational mode, ω² = 3.5 k_t/m, damping ratio 1.7 ζ), a rolling sphere with rolling
resistance (the rolling spring makes it ω² = 5.55 k_t/m) and a bonded chain with Cundall damping
(shear and bending through the lever L/2) — each run at 0.5, 0.7, 0.9 and 0.95 of dt_crit with
one ``workbench run``: every theory check passes (or is not comparable with its reason) and the
command exits 0. Before the fix the sticking sphere at 0.9 slipped at 4e-4 m/s on own and LAMMPS
(tolerance 6.5e-5).
"""

from __future__ import annotations

import json

import pytest

pytestmark = [pytest.mark.engine, pytest.mark.slow]

FRACTIONS = "0.5,0.7,0.9,0.95"
SYSTEMS = {
    "sticking sphere": ("friction_slope", ["slope_deg=5", "restitution=0.5"],
                        ["own", "liggghts", "yade", "lammps"], "slip_velocity_m_s"),
    "rolling resistance": ("friction_slope", ["rolling_friction=0.1", "restitution=0.5"],
                           ["own", "liggghts", "lammps"], "acceleration_m_s2"),
    "bonded chain": ("bonded_beam_break", ["n_spheres=4"], ["own", "yade", "lammps"],
                     "tip_deflection_m"),
}


@pytest.mark.parametrize("system", list(SYSTEMS))
def test_every_dt_fraction_below_one_passes_the_theory_checks_on_every_engine(
        system, cli, tmp_path):
    case, sets, engines, key = SYSTEMS[system]
    argv = ["run", case, "--sweep", f"dt_fraction={FRACTIONS}", "--out", str(tmp_path)]
    for s in sets:
        argv += ["--set", s]
    for e in engines:
        argv += ["--engine", e]
    proc = cli(*argv, timeout=1200)
    summary = json.loads((tmp_path / "summary.json").read_text())
    theory = [c for c in summary["checks"] if c["reference_kind"] == "theory"]
    bad = [f"{c['variant']} {c['engine']} {c['observable']}: {c['reason']}" for c in theory
           if c["verdict"] not in ("pass", "not-comparable")]
    assert not bad, "\n".join(bad)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    runs = {(r["variant"], r["engine"]) for r in summary["runs"] if r["status"] == "ok"}
    assert len(runs) == 4 * len(engines)
    for fraction in FRACTIONS.split(","):
        for engine in engines:
            (row,) = [c for c in theory if c["observable"] == key and c["engine"] == engine
                      and f"dt_fraction={fraction}" in c["variant"].split(",")]
            assert row["verdict"] == "pass", row
