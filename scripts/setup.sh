#!/usr/bin/env bash
# Idempotent set-up for `make demo` and `make test` on Debian 12:
#   1. Debian packages: the engines (liggghts, yade) and the headless tools the tests use
#      (chromium for the report test, libosmesa6 for off-screen pyvista rendering, slurm-wlm
#      and munge for the single-node SLURM test of the cluster executor, GNU time for the peak
#      memory that `workbench bench` reports).
#   2. A virtual environment at .venv with the workbench and its dependencies at the exact
#      versions of requirements.lock (the pinned lammps and mpich wheels among them).
#      Reinstalled only when pyproject.toml or requirements.lock changes; `make lock`
#      (scripts/lock.sh) refreshes the lock from pyproject.toml's ranges.
set -euo pipefail
cd "$(dirname "$0")/.."

DEB_PACKAGES=(liggghts yade chromium libosmesa6 slurm-wlm munge time)
missing=()
for pkg in "${DEB_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
if ((${#missing[@]})); then
    if [[ $(id -u) -eq 0 ]] && command -v apt-get >/dev/null; then
        echo "setup: installing Debian packages: ${missing[*]}"
        export DEBIAN_FRONTEND=noninteractive
        apt-get update -qq
        # --no-install-recommends: liggghts otherwise pulls in ParaView and hundreds of packages.
        apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
    else
        echo "setup: missing Debian packages: ${missing[*]}" >&2
        echo "setup: install them with: sudo apt-get install --no-install-recommends ${missing[*]}" >&2
        echo "setup: carrying on; the workbench will use the engines it finds (see: workbench doctor)" >&2
    fi
fi

PYTHON=${PYTHON:-python3}
if [[ ! -x .venv/bin/python ]]; then
    echo "setup: creating .venv with $($PYTHON --version)"
    "$PYTHON" -m venv .venv
fi
stamp=.venv/.workbench-installed
want=$(cat pyproject.toml requirements.lock | sha256sum | cut -d' ' -f1)
if [[ ! -f $stamp || $(cat "$stamp") != "$want" ]]; then
    echo "setup: installing the workbench and its locked dependencies into .venv (log: .venv/install.log)"
    # requirements.lock pins every package (pip, setuptools and wheel included), so every
    # machine gets the same numpy, numba, pandas, ...; the project itself goes in on top,
    # editable, built with the pinned setuptools (no build isolation: nothing unpinned).
    pins() { grep -iE "^($1)==" requirements.lock; }
    if ! { .venv/bin/python -m pip install -q $(pins 'pip|setuptools|wheel') &&
           .venv/bin/python -m pip install -q -r requirements.lock &&
           .venv/bin/python -m pip install -q --no-deps --no-build-isolation -e . &&
           .venv/bin/python -m pip check; } > .venv/install.log 2>&1; then
        tail -n 30 .venv/install.log >&2
        echo "setup: pip install failed; see .venv/install.log" >&2
        exit 1
    fi
    echo "$want" > "$stamp"
fi
