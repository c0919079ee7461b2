#!/usr/bin/env bash
# Idempotent set-up for `make demo` and `make test` on Debian 12:
#   1. Debian packages: the engines (liggghts, yade) and the headless tools the tests use
#      (chromium for the report test, libosmesa6 for off-screen pyvista rendering, slurm-wlm
#      and munge for the single-node SLURM test of the cluster executor, GNU time for the peak
#      memory that `workbench bench` reports, libgomp1 for the thread pool of own_solver's
#      parallel loops).
#   2. A virtual environment at .venv with the workbench and its dependencies at the exact
#      versions of requirements.lock (the pinned lammps and mpich wheels among them).
#      Reinstalled only when pyproject.toml or requirements.lock changes; `make lock`
#      (scripts/lock.sh) refreshes the lock from pyproject.toml's ranges.
set -euo pipefail
cd "$(dirname "$0")/.."

DEB_PACKAGES=(liggghts yade chromium libosmesa6 slurm-wlm munge time libgomp1)
missing=()
for pkg in "${DEB_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || missing+=("$pkg")
done
if ((${#missing[@]})); then
    if [[ $(id -u) -eq 0 ]] && command -v apt-get >/dev/null; then
        echo "setup: installing Debian packages: ${missing[*]}"
        export DEBIAN_FRONTEND=noninteractive
        # Acquire::Retries: a dropped download is fetched again rather than failing the set-up.
        apt-get update -qq -o Acquire::Retries=5
        # --no-install-recommends: liggghts otherwise pulls in ParaView and hundreds of packages.
        apt-get install -y -qq -o Acquire::Retries=5 --no-install-recommends "${missing[@]}" >/dev/null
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
    install() {
        .venv/bin/python -m pip install -q --retries 10 --timeout 60 "$@" \
            $(pins 'pip|setuptools|wheel') &&
        .venv/bin/python -m pip install -q --retries 10 --timeout 60 "$@" -r requirements.lock &&
        .venv/bin/python -m pip install -q --no-deps --no-build-isolation -e . &&
        .venv/bin/python -m pip check
    }
    # pip retries a refused or timed-out connection (--retries) but not a response that ends
    # early: a truncated index page fails as a JSONDecodeError. So the whole install is tried
    # again, up to four times, the later tries without pip's HTTP cache, which may hold the
    # truncated page. Every try is in the log.
    : > .venv/install.log
    for attempt in 1 2 3 4; do
        cache=(); ((attempt == 1)) || cache=(--no-cache-dir)
        echo "setup: pip install, try $attempt" >> .venv/install.log
        if install "${cache[@]}" >> .venv/install.log 2>&1; then
            break
        fi
        if ((attempt == 4)); then
            tail -n 30 .venv/install.log >&2
            echo "setup: pip install failed four times; see .venv/install.log" >&2
            exit 1
        fi
        echo "setup: pip install failed (try $attempt of 4); trying again in $((15 * attempt)) s" >&2
        sleep $((15 * attempt))
    done
    echo "$want" > "$stamp"
fi
