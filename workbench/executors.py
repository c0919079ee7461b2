"""Where runs execute: a local pool (default) or a SLURM cluster through submitit.

An executor takes prepared runs (``runner.Prepared``: rendered, keyed, their directories known)
and calls ``on_done(prep, outcome)`` as each finishes. Both executors write into the same run
store, so a suite started on a laptop can be finished on a cluster and the other way round.

* ``LocalExecutor(jobs)``: a pool of ``jobs`` threads. Every engine is a subprocess in its own
  process group, so threads are enough (the GIL is released while a thread waits); each engine
  gets its thread count pinned by its profile, so ``jobs`` runs use ``jobs`` cores (times the MPI
  ranks with ``--mpi-ranks``). On Ctrl-C every live engine process group is killed, the runs
  that were running are recorded as interrupted and the runs not yet started are left for the
  next invocation.
* ``SlurmExecutor``: one job array through submitit (``sbatch`` once per suite), each element
  running ``Runner.execute_prepared`` on a node with the run store on a shared filesystem.
  Completion is read from submitit's result file; a job that leaves the queue without one (time
  limit, node failure, killed) becomes a run with status ``timeout`` or ``error`` carrying the
  tail of the job's log. This works without SLURM accounting (no ``sacct`` needed).
"""

from __future__ import annotations

import shutil
import subprocess
import time
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ThreadPoolExecutor, wait
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

from .engines.process import interrupt_all
from .errors import InputError
from .records import Prepared, RunOutcome


class Runner(Protocol):
    """What an executor needs of the runner (workbench.runner.Runner)."""

    def execute_prepared(self, prep: Prepared) -> RunOutcome: ...

    def record_failure(self, prep: Prepared, status: str, reason: str, evidence: str = "", *,
                       done: bool = True) -> RunOutcome: ...

    def max_threads(self) -> int: ...

    settings: Any  # planning.RunSettings (mpi_ranks)
    progress: Any  # progress.Progress

OnStart = Callable[[Prepared], None]
OnDone = Callable[[Prepared, RunOutcome], None]
EXECUTORS = ("local", "slurm")


class LocalExecutor:
    name = "local"

    def __init__(self, jobs: int = 1) -> None:
        if not isinstance(jobs, int) or isinstance(jobs, bool) or jobs < 1:
            raise InputError("--jobs", jobs, "an integer >= 1")
        self.jobs = jobs

    def run(self, runner: Runner, preps: Sequence[Prepared], on_start: OnStart,
            on_done: OnDone) -> None:
        def task(prep: Prepared) -> RunOutcome:
            on_start(prep)
            return runner.execute_prepared(prep)

        pool = ThreadPoolExecutor(max_workers=self.jobs, thread_name_prefix="workbench-run")
        futures: dict[Future, Prepared] = {pool.submit(task, p): p for p in preps}
        pending = set(futures)
        try:
            while pending:
                finished, pending = wait(pending, return_when=FIRST_COMPLETED)
                for fut in finished:
                    on_done(futures[fut], fut.result())
        except KeyboardInterrupt:
            # Stop what has not started, kill what runs; each running thread then records
            # its run as interrupted (run.json done=false) and returns.
            for fut in pending:
                fut.cancel()
            interrupt_all()
            for fut in pending:
                if fut.cancelled():
                    continue
                try:
                    on_done(futures[fut], fut.result(timeout=60))
                except BaseException:  # noqa: BLE001 - best effort while stopping
                    pass
            pool.shutdown(wait=True, cancel_futures=True)
            raise
        pool.shutdown(wait=True)


@dataclass(frozen=True)
class SlurmOptions:
    partition: str | None = None
    time_min: int = 60
    cpus_per_task: int | None = None
    job_name: str = "workbench"
    poll_s: float = 1.0
    #: after the job left the queue, how long to wait for its result file (shared filesystems
    #: can show a file late)
    grace_s: float = 10.0

    def __post_init__(self) -> None:
        if self.partition is not None and (not self.partition.strip()
                                           or not self.partition.replace("-", "").replace(
                                               "_", "").isalnum()):
            raise InputError("--slurm-partition", self.partition,
                             "a SLURM partition name (letters, digits, - and _)")
        if not isinstance(self.time_min, int) or self.time_min < 1:
            raise InputError("--slurm-time-min", self.time_min, "an integer number of minutes >= 1")
        if self.cpus_per_task is not None and (not isinstance(self.cpus_per_task, int)
                                               or self.cpus_per_task < 1):
            raise InputError("--slurm-cpus-per-task", self.cpus_per_task, "an integer >= 1")


#: Launcher variables of the job step. An engine linked against MPI (LIGGGHTS: Open MPI) that
#: sees them tries to join the step through PMI instead of starting as a singleton, and fails
#: (measured: ``liggghts -h`` prints nothing inside ``srun``). The engine is one task of the job:
#: it runs serially, or under its own ``mpirun`` (``--mpi-ranks``) on the job's node.
_STEP_PREFIXES = ("SLURM_", "SLURMD_", "PMI_", "PMIX_", "OMPI_MCA_orte_", "OMPI_MCA_ess")


def remote_execute(runner: Runner, prep: Prepared) -> RunOutcome:
    """The function a SLURM job runs (pickled by submitit): one run into the shared store."""
    import os

    for name in [n for n in os.environ if n.startswith(_STEP_PREFIXES)]:
        del os.environ[name]
    return runner.execute_prepared(prep)


class SlurmExecutor:
    name = "slurm"

    def __init__(self, folder: Path, options: SlurmOptions, *, parallelism: int = 256) -> None:
        missing = [c for c in ("sbatch", "squeue", "scancel") if shutil.which(c) is None]
        if missing:
            raise InputError("--executor", "slurm", "a machine with the SLURM client commands "
                             "on PATH", f"not found: {', '.join(missing)}")
        try:
            import submitit  # noqa: F401
        except ImportError as exc:
            raise InputError("--executor", "slurm", "the submitit package installed",
                             "pip install submitit") from exc
        self.folder = Path(folder)
        self.options = options
        self.parallelism = max(1, int(parallelism))

    def _executor(self, runner: Runner):
        import submitit

        ex = submitit.SlurmExecutor(folder=self.folder / "%j", max_num_timeout=0)
        cpus = self.options.cpus_per_task or max(
            runner.settings.mpi_ranks,
            runner.max_threads())
        params: dict[str, Any] = dict(time=self.options.time_min, cpus_per_task=cpus,
                                      ntasks_per_node=1, nodes=1, job_name=self.options.job_name,
                                      array_parallelism=self.parallelism)
        if self.options.partition:
            params["partition"] = self.options.partition
        ex.update_parameters(**params)
        return ex

    @staticmethod
    def _queued() -> set[str] | None:
        """Job ids still known to the controller (array elements expanded), or None when
        squeue cannot answer (then nothing is declared dead)."""
        try:
            out = subprocess.run(["squeue", "-h", "-r", "-o", "%i"], capture_output=True,
                                 text=True, timeout=30, stdin=subprocess.DEVNULL)
        except (OSError, subprocess.SubprocessError):
            return None
        if out.returncode != 0:
            return None
        return {line.strip() for line in out.stdout.splitlines() if line.strip()}

    @staticmethod
    def _log_tail(job, n: int = 30) -> str:
        parts = []
        for label, path in (("stderr", job.paths.stderr), ("stdout", job.paths.stdout)):
            try:
                lines = Path(path).read_text(errors="replace").splitlines()[-n:]
            except OSError:
                continue
            if lines:
                parts.append(f"[slurm {label} {path}]\n" + "\n".join(lines))
        return "\n".join(parts)

    def run(self, runner: Runner, preps: Sequence[Prepared], on_start: OnStart,
            on_done: OnDone) -> None:
        if not preps:
            return
        ex = self._executor(runner)
        jobs = ex.map_array(remote_execute, [runner] * len(preps), list(preps))
        for prep in preps:
            on_start(prep)
        runner.progress.message(f"slurm: submitted job array {jobs[0].job_id.split('_')[0]} "
                                f"({len(jobs)} runs), logs in {self.folder}")
        pending = dict(zip(range(len(jobs)), zip(jobs, preps, strict=True), strict=True))
        gone_since: dict[int, float] = {}
        deadline = time.time() + 60.0 * self.options.time_min + 600.0 + 60.0 * len(preps) \
            / self.parallelism * self.options.time_min
        try:
            while pending:
                queued = self._queued()
                now = time.time()
                for i, (job, prep) in list(pending.items()):
                    if job.paths.result_pickle.exists():
                        del pending[i]
                        on_done(prep, self._outcome(runner, job, prep))
                        continue
                    if queued is not None and job.job_id not in queued:
                        first = gone_since.setdefault(i, now)
                        if now - first >= self.options.grace_s:
                            del pending[i]
                            on_done(prep, self._died(runner, job, prep))
                    elif now > deadline:
                        job.cancel(check=False)
                        del pending[i]
                        on_done(prep, runner.record_failure(
                            prep, "timeout", f"SLURM job {job.job_id} did not finish within "
                            f"the suite's deadline; cancelled", self._log_tail(job)))
                if pending:
                    time.sleep(self.options.poll_s)
        except KeyboardInterrupt:
            for job, prep in pending.values():
                job.cancel(check=False)
                runner.record_failure(prep, "interrupted",
                                      f"SLURM job {job.job_id} cancelled by the user (Ctrl-C)",
                                      done=False)
            raise

    @staticmethod
    def _outcome(runner: Runner, job, prep: Prepared) -> RunOutcome:
        try:
            return job.result()
        except Exception as exc:  # the job's Python failed outside the run's own handling
            return runner.record_failure(prep, "error", f"SLURM job {job.job_id} failed: "
                                         f"{type(exc).__name__}: {str(exc).splitlines()[0]}",
                                         SlurmExecutor._log_tail(job))

    @staticmethod
    def _died(runner: Runner, job, prep: Prepared) -> RunOutcome:
        tail = SlurmExecutor._log_tail(job)
        if "DUE TO TIME LIMIT" in tail or "TIMEOUT" in tail:
            status, why = "timeout", "reached its SLURM time limit"
        else:
            status, why = "error", "left the queue without a result (killed or node failure)"
        return runner.record_failure(prep, status, f"SLURM job {job.job_id} {why}", tail)


def make_executor(name: str, *, jobs: int, out_dir: Path, slurm: SlurmOptions | None = None):
    if name == "local":
        return LocalExecutor(jobs)
    if name == "slurm":
        return SlurmExecutor(Path(out_dir) / "slurm", slurm or SlurmOptions(), parallelism=jobs)
    raise InputError("--executor", name, f"one of {', '.join(EXECUTORS)}")
