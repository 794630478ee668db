#!/usr/bin/env bash
# Create (or refresh) the project's development virtual environment.
#
# Usage:  bash tools/setup.sh
#
# Idempotent: creates .venv in the repository root with python3.11 (falling
# back to python3) only if it is missing, then upgrades pip and installs the
# package in editable mode with its test and ROS 2 (pip wheels) extras:
#     pip install -e '.[test,ros]'
# and compiles the models' numba kernels (python -m trum_ros.model.warmup: about a
# minute once; cached next to the sources, so the first `trum sim` starts at once).
# Running it again only re-checks / updates the installed packages.
set -euo pipefail

REPO_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$REPO_ROOT"
VENV="$REPO_ROOT/.venv"

log() { printf '[setup.sh] %s\n' "$*"; }

if [[ -x "$VENV/bin/python" ]] && "$VENV/bin/python" -c 'import sys' >/dev/null 2>&1; then
    log "using existing virtual environment $VENV ($("$VENV/bin/python" --version 2>&1))"
else
    if [[ -e "$VENV" ]]; then
        log "removing broken virtual environment $VENV"
        rm -rf "$VENV"
    fi
    PYTHON=""
    for candidate in python3.11 python3; do
        if command -v "$candidate" >/dev/null 2>&1 && "$candidate" -c 'import sys' >/dev/null 2>&1; then
            PYTHON="$candidate"
            break
        fi
    done
    if [[ -z "$PYTHON" ]]; then
        echo '[setup.sh] ERROR: neither python3.11 nor python3 found on PATH' >&2
        exit 1
    fi
    if ! "$PYTHON" -c 'import sys; sys.exit(sys.version_info < (3, 10))'; then
        echo "[setup.sh] ERROR: $PYTHON is $("$PYTHON" --version 2>&1); trum_ros needs Python >= 3.10" >&2
        exit 1
    fi
    log "creating virtual environment $VENV with $PYTHON ($("$PYTHON" --version 2>&1))"
    "$PYTHON" -m venv "$VENV"
fi

log 'upgrading pip'
"$VENV/bin/python" -m pip install --upgrade pip

log "installing trum_ros in editable mode: pip install -e '.[test,ros]'"
"$VENV/bin/python" -m pip install -e '.[test,ros]'

log 'compiling the model kernels once (numba caches them): python -m trum_ros.model.warmup'
"$VENV/bin/python" -m trum_ros.model.warmup

log "done: $("$VENV/bin/python" --version 2>&1) in $VENV"
