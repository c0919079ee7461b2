"""Bad input is refused before anything runs: exit status 2, a message naming the parameter, the
value and what is allowed (unknown names list the known ones with a did-you-mean), and nothing
is written. Each class of bad input is tried through the command line in-process (fast: nothing
runs), and a few through a real subprocess to prove the process exit status."""

from __future__ import annotations

import pytest

from workbench import cli

CASE = "elastic_impact"

# (id, argv after "run", words the message must contain)
BAD_RUNS = [
    ("restitution-zero", [CASE, "--set", "restitution=0"], ["restitution", "'0'", "(0, 1]"]),
    ("restitution-above-one", [CASE, "--set", "restitution=1.5"],
     ["restitution", "'1.5'", "(0, 1]"]),
    ("restitution-negative", [CASE, "--set", "restitution=-0.2"], ["restitution", "(0, 1]"]),
    ("radius-negative", [CASE, "--set", "radius_m=-0.01"], ["radius_m", "'-0.01'", "(0, 100)"]),
    ("radius-nan", [CASE, "--set", "radius_m=nan"], ["radius_m", "'nan'"]),
    ("radius-not-a-number", [CASE, "--set", "radius_m=big"], ["radius_m", "'big'"]),
    ("poisson-at-half", [CASE, "--set", "poisson_ratio=0.5"], ["poisson_ratio", "'0.5'", "0.5)"]),
    ("poisson-above-half", [CASE, "--set", "poisson_ratio=0.7"], ["poisson_ratio", "0.5)"]),
    ("dt-above-critical", [CASE, "--set", "dt_s=1e-3"],
     ["dt_s", "critical time step", "force_dt=true"]),
    ("unknown-case", ["elastic_impac"], ["case", "elastic_impac", "elastic_impact",
                                         "restitution_drop", "did you mean 'elastic_impact'"]),
    ("unknown-engine", [CASE, "--engine", "lamps"],
     ["--engine", "'lamps'", "own, liggghts, yade, lammps", "did you mean 'lammps'"]),
    ("unknown-parameter", [CASE, "--set", "radius=0.01"],
     ["radius", "radius_m", "restitution", "did you mean 'radius_m'"]),
    ("set-without-equals", [CASE, "--set", "restitution"],
     ["--set", "'restitution'", "NAME=VALUE"]),
    ("set-empty-value", [CASE, "--set", "restitution="], ["--set", "NAME=VALUE"]),
    ("set-empty-name", [CASE, "--set", "=0.5"], ["--set", "'=0.5'", "NAME=VALUE"]),
    ("enum-word", [CASE, "--set", "geometry=sphere_plane"],
     ["geometry", "sphere_plane", "sphere_sphere", "sphere_wall"]),
    ("boolean-word", [CASE, "--set", "force_dt=yes"], ["force_dt", "'yes'", "true", "false"]),
    ("clamp-with-tension", [CASE, "--set", "tension_at_separation=true"],
     ["tension_at_separation", "clamp_corrected"]),
    ("injection-in-a-word", [CASE, "--set", "geometry=sphere_wall\nshell rm -rf /"],
     ["geometry", "sphere_wall", "sphere_sphere"]),
    ("injection-in-a-number", [CASE, "--set", "radius_m=0.01\nrun 1000000"], ["radius_m"]),
    ("sweep-bad-range", [CASE, "--sweep", "restitution=0.1:1"], ["--sweep", "start:stop:count"]),
    ("sweep-bad-value", [CASE, "--sweep", "restitution=0.5,2"], ["restitution", "'2'"]),
    ("set-without-case", ["--set", "restitution=0.5"], ["--set/--sweep", "CASE"]),
    ("jobs-zero", [CASE, "--jobs", "0"], ["--jobs", "0", "integer >= 1"]),
    ("timeout-negative", [CASE, "--timeout", "-5"], ["--timeout", "-5", "positive"]),
    ("timeout-nan", [CASE, "--timeout", "nan"], ["--timeout", "positive"]),
    ("mpi-ranks-zero", [CASE, "--mpi-ranks", "0"], ["--mpi-ranks", "0", "integer >= 1"]),
    ("mpi-on-a-serial-engine", [CASE, "--mpi-ranks", "2", "--engine", "yade"],
     ["--mpi-ranks", "2", "liggghts and lammps", "yade"]),
    ("slurm-option-without-slurm", [CASE, "--slurm-partition", "debug"],
     ["--slurm-*", "--executor slurm"]),
    ("slurm-time-zero", [CASE, "--executor", "slurm", "--slurm-time-min", "0"],
     ["--slurm-time-min", "0", ">= 1"]),
    ("slurm-bad-partition", [CASE, "--executor", "slurm", "--slurm-partition", "a;b"],
     ["--slurm-partition", "'a;b'", "partition name"]),
]


def _run_main(argv, capsys):
    rc = cli.main(argv)
    captured = capsys.readouterr()
    return rc, captured.out, captured.err


@pytest.mark.parametrize("argv,words", [(a, w) for _, a, w in BAD_RUNS],
                         ids=[i for i, _, _ in BAD_RUNS])
def test_bad_input_exits_2_names_parameter_value_and_allowed_and_writes_nothing(
        argv, words, tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("WORKBENCH_CONFIG", raising=False)
    monkeypatch.chdir(tmp_path)  # a default --out would land here
    out = tmp_path / "out"
    rc, stdout, stderr = _run_main(["run", *argv, "--out", str(out)], capsys)
    assert rc == 2, (stdout, stderr)
    assert stderr.startswith("workbench: bad input: ")
    assert "allowed" in stderr
    for w in words:
        assert w in stderr, (w, stderr)
    assert not out.exists(), "bad input must write nothing"
    assert list(tmp_path.iterdir()) == []


def test_the_process_exit_status_is_2_for_bad_input(cli, tmp_path):
    out = tmp_path / "out"
    proc = cli("run", CASE, "--set", "restitution=1.5", "--out", str(out))
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert "restitution: got '1.5'; allowed: a number in (0, 1]" in proc.stderr
    assert not out.exists()


def test_an_unknown_option_or_executor_is_a_usage_error_exit_2(cli, tmp_path):
    proc = cli("run", CASE, "--executor", "pbs", "--out", str(tmp_path / "o"))
    assert proc.returncode == 2
    assert "--executor" in proc.stderr and "'local', 'slurm'" in proc.stderr
    proc = cli("run", CASE, "--jobs", "two", "--out", str(tmp_path / "o"))
    assert proc.returncode == 2 and "--jobs" in proc.stderr
    assert not (tmp_path / "o").exists()


def _config(tmp_path, text):
    path = tmp_path / "workbench.toml"
    path.write_text(text)
    return path


@pytest.mark.parametrize("text,words", [
    ('[engines.lammps]\nexecutable = "/nonexistent/lmp"\n',
     ["[engines.lammps] executable", "/nonexistent/lmp", "does not exist or is not executable"]),
    ('[engines.liggghts]\nexecutable = "/etc/hostname"\n',
     ["[engines.liggghts] executable", "/etc/hostname", "an executable file that runs the engine"]),
    ('[engines.lamps]\nexecutable = "/usr/bin/true"\n',
     ["[engines.lamps]", "own, liggghts, yade, lammps"]),
    ('[engines.lammps]\nexecutabel = "/usr/bin/lmp"\n', ["key", "executabel", "executable"]),
    ('[engines.lammps]\nthreads = 0\n', ["threads", "0", "integer in [1, 4096]"]),
    ('[engines.lammps\n', ["valid TOML"]),
], ids=["missing-path", "not-executable", "unknown-engine", "unknown-key", "threads", "toml"])
def test_a_bad_configuration_file_is_refused_like_bad_input(text, words, tmp_path, capsys,
                                                              monkeypatch):
    monkeypatch.delenv("WORKBENCH_CONFIG", raising=False)
    cfg = _config(tmp_path, text)
    out = tmp_path / "out"
    # with and without --engine: a configured engine that cannot run is never silently skipped
    engine = "liggghts" if "liggghts" in text else "lammps"
    for extra in ([], ["--engine", engine]):
        rc, stdout, stderr = _run_main(["--config", str(cfg), "run", CASE, *extra,
                                        "--out", str(out)], capsys)
        assert rc == 2, (stdout, stderr)
        assert str(cfg) in stderr
        for w in words:
            assert w in stderr, (w, stderr)
        assert not out.exists()


def test_a_bad_config_named_by_the_environment_is_refused(tmp_path, capsys, monkeypatch):
    cfg = _config(tmp_path, '[engines.yade]\nexecutable = "/opt/yade/bin/nothing"\n')
    monkeypatch.setenv("WORKBENCH_CONFIG", str(cfg))
    rc, _, stderr = _run_main(["run", CASE, "--out", str(tmp_path / "out")], capsys)
    assert rc == 2
    assert "[engines.yade] executable" in stderr and "/opt/yade/bin/nothing" in stderr
    monkeypatch.setenv("WORKBENCH_CONFIG", str(tmp_path / "missing.toml"))
    rc, _, stderr = _run_main(["run", CASE, "--out", str(tmp_path / "out")], capsys)
    assert rc == 2 and "WORKBENCH_CONFIG" in stderr and "missing.toml" in stderr
    assert not (tmp_path / "out").exists()
