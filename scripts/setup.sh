#!/usr/bin/env bash
# TetherSim bootstrap: one command from a fresh clone to a working venv.
#
#   bash scripts/setup.sh          (from any directory; `make setup` runs it)
#
# Needs Python 3.11, cmake (>= 3.20) and a C/C++ compiler; no ROS install.
# Steps, each skipped when its inputs have not changed since it last succeeded
# (hashes kept in .venv/.setup-stamp.<step>; .venv/.setup-stamp holds the hash
# of everything, for the "all up to date" fast path):
#   1. .venv     create it with python3.11 (or python3 if that is 3.11); upgrade pip
#   2. requirements   pip install -r requirements.txt        (requirements.txt)
#   3. tether_msgs    build the ROS 2 interface package with rosidl and install it
#                     (tether_msgs/*)
#   4. project        pip install --no-deps . (not editable: the ROS data files
#                     must be installed)  (pyproject.toml, tether_sim, tether_control,
#                     tether_msgs_py, and the data files in ros/, launch/, config/)
# Environment knobs: PYTHON=/path/to/python3.11 to choose the interpreter;
# SETUP_FORCE=1 to redo every step. Nothing is exported beyond this script.
set -Eeuo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

VENV="$ROOT/.venv"
VPY="$VENV/bin/python"
STAMP="$VENV/.setup-stamp"
CURRENT_STEP="start"
PIP_UPGRADED=""

log() { printf '[setup] %s\n' "$*"; }
die() {
    printf '[setup] ERROR: %s\n' "$*" >&2
    exit 1
}
on_error() {
    local rc=$?
    printf '[setup] ERROR: step "%s" failed (exit %s); see the output above.\n' \
        "$CURRENT_STEP" "$rc" >&2
    exit "$rc"
}
trap on_error ERR

# One line per set-up step, "[setup] requirements ... 41 s"; the tools' full output goes to
# $SETUP_LOG (the output of the last run that had work to do: the first step empties it).
# When a step fails: its last lines on stderr, the path of the full log, and the tool's exit
# code as the script's.   step NAME COMMAND [ARG...]
SETUP_LOG="$VENV/setup.log"
SETUP_LOG_STARTED=""
SETUP_TAIL_LINES=30
step() {
    local name="$1" rc=0 t0=$SECONDS
    shift
    CURRENT_STEP="$name"
    mkdir -p "$(dirname "$SETUP_LOG")"
    if [[ -z "$SETUP_LOG_STARTED" ]]; then
        printf '[setup] %s\n' "$(date -u '+%Y-%m-%d %H:%M:%S UTC')" >"$SETUP_LOG"
        SETUP_LOG_STARTED=1
    fi
    printf '\n[setup] ---- %s: %s\n' "$name" "$*" >>"$SETUP_LOG"
    printf '[setup] %s ... ' "$name"
    "$@" >>"$SETUP_LOG" 2>&1 </dev/null || rc=$?
    if ((rc != 0)); then
        printf 'FAILED after %s s\n' "$((SECONDS - t0))"
        {
            printf '[setup] ERROR: step "%s" failed (exit %s); its last lines:\n' "$name" "$rc"
            tail -n "$SETUP_TAIL_LINES" "$SETUP_LOG" | sed 's/^/    /'
            printf '[setup] full log: %s\n' "$SETUP_LOG"
        } >&2
        exit "$rc"
    fi
    printf '%s s\n' "$((SECONDS - t0))"
}

# Quieter, non-interactive pip for this script only.
export PIP_DISABLE_PIP_VERSION_CHECK=1 PIP_NO_INPUT=1

# ---------------------------------------------------------------- hashing
# Files of the given paths: tracked and untracked-but-not-ignored files when
# this is a git work tree (so a new module not yet committed still counts),
# else every file below them except build products.
list_files() {
    if git -C "$ROOT" rev-parse --is-inside-work-tree >/dev/null 2>&1; then
        git -C "$ROOT" ls-files -z --cached --others --exclude-standard -- "$@"
    else
        find "$@" -type f ! -path '*/__pycache__/*' ! -path '*/build/*' \
            ! -path '*.egg-info/*' -print0 2>/dev/null
    fi
}

# sha256 over (path, content) of the files of the given paths, in a stable order.
hash_paths() {
    list_files "$@" | sort -z | while IFS= read -r -d '' f; do
        if [[ -f "$f" ]]; then
            printf '%s  %s\n' "$(sha256sum <"$f" | cut -d' ' -f1)" "$f"
        fi
    done | sha256sum | cut -d' ' -f1
}

py_sources() {
    # The Python packages of the project (every file: .py and package data).
    local d
    for d in tether_base tether_sim tether_control tether_msgs_py; do
        [[ -d "$d" ]] && printf '%s\n' "$d"
    done
    return 0
}

stamp_ok() { [[ -f "$STAMP.$1" && "$(cat "$STAMP.$1")" == "$2" && -z "${SETUP_FORCE:-}" ]]; }
stamp_write() { printf '%s\n' "$2" >"$STAMP.$1"; }

# ---------------------------------------------------------------- 1. venv
CURRENT_STEP="venv"
pick_python() {
    local cand
    for cand in "${PYTHON:-}" python3.11 python3; do
        [[ -n "$cand" ]] || continue
        command -v "$cand" >/dev/null 2>&1 || continue
        if "$cand" -c 'import sys; sys.exit(0 if sys.version_info[:2] == (3, 11) else 1)' 2>/dev/null; then
            command -v "$cand"
            return 0
        fi
    done
    return 1
}

if [[ ! -x "$VPY" ]]; then
    if [[ -e "$VENV" ]]; then
        die "$VENV exists but has no bin/python; remove it (rm -rf .venv) and run again"
    fi
    BASE_PY="$(pick_python)" || die "Python 3.11 not found (tried \$PYTHON, python3.11, python3); install it or set PYTHON=/path/to/python3.11"
    mkdir -p "$VENV"  # for the log; venv fills it
    step "venv ($BASE_PY, $("$BASE_PY" --version 2>&1))" "$BASE_PY" -m venv "$VENV"
    step "pip upgrade" "$VPY" -m pip install --upgrade pip
    PIP_UPGRADED=1
else
    "$VPY" -c 'import sys; sys.exit(0 if sys.version_info[:2] == (3, 11) else 1)' \
        || die "$VENV is not a Python 3.11 venv ($("$VPY" --version 2>&1)); remove it (rm -rf .venv) and run again"
fi

# The ROS 2 shell set-up .venv/setup.bash (from ros/setup.bash) puts this folder on PYTHONPATH
# for a ros2 CLI of another environment: it holds only the tether_msgs Python package, a link
# into site-packages (installed by step 3). Cheap, so made on every run.
mkdir -p "$VENV/lib/tethersim_ros_python"
ln -sfn ../python3.11/site-packages/tether_msgs "$VENV/lib/tethersim_ros_python/tether_msgs"

# ---------------------------------------------------------------- hashes
[[ -f requirements.txt ]] || die "requirements.txt missing in $ROOT"
[[ -f tether_msgs/package.xml && -f tether_msgs/pyproject.toml ]] || die "tether_msgs/ is incomplete (package.xml, pyproject.toml)"
[[ -f pyproject.toml ]] || die "pyproject.toml missing in $ROOT"

H_REQ="$(hash_paths requirements.txt)"
H_MSGS="$(hash_paths tether_msgs)"
mapfile -t PY_DIRS < <(py_sources)
H_PROJ="$(hash_paths pyproject.toml "${PY_DIRS[@]}" ros launch config)"  # + the ROS data files
H_ALL="$(printf '%s %s %s\n' "$H_REQ" "$H_MSGS" "$H_PROJ" | sha256sum | cut -d' ' -f1)"

# What is installed, without importing rclpy (one cheap interpreter start).
installed() {
    "$VPY" -c '
import sys
from importlib import metadata
for dist in sys.argv[1:]:
    try:
        metadata.version(dist)
    except metadata.PackageNotFoundError:
        sys.exit(1)
' "$@"
}

if [[ -z "${SETUP_FORCE:-}" && -f "$STAMP" && "$(cat "$STAMP")" == "$H_ALL" ]] \
    && installed ros-rclpy ros-tether-msgs tethersim \
    && [[ -f "$VENV/share/ament_index/resource_index/packages/tether_msgs" ]]; then
    log "everything up to date ($VENV)"
    exit 0
fi
rm -f "$STAMP"

# ---------------------------------------------------------------- 2. requirements
CURRENT_STEP="requirements"
if stamp_ok requirements "$H_REQ" && installed ros-rclpy ros-rmw-fastrtps-cpp numpy; then
    log "requirements: up to date"
else
    if [[ -z "${PIP_UPGRADED:-}" ]]; then
        step "pip upgrade" "$VPY" -m pip install --upgrade pip
    fi
    step "requirements" "$VPY" -m pip install -r requirements.txt
    stamp_write requirements "$H_REQ"
fi

# ---------------------------------------------------------------- 3. tether_msgs
CURRENT_STEP="tether_msgs"
if stamp_ok tether_msgs "$H_MSGS" && installed ros-tether-msgs \
    && [[ -f "$VENV/share/ament_index/resource_index/packages/tether_msgs" ]]; then
    log "tether_msgs: up to date"
else
    command -v cmake >/dev/null 2>&1 || die "cmake not found: it is needed to build tether_msgs (apt-get install cmake)"
    command -v c++ >/dev/null 2>&1 || command -v g++ >/dev/null 2>&1 \
        || die "no C++ compiler found: it is needed to build tether_msgs (apt-get install g++)"
    step "tether_msgs (rosidl build, about half a minute)" \
        "$VPY" -m pip install --no-deps --force-reinstall ./tether_msgs
    stamp_write tether_msgs "$H_MSGS"
fi

# ---------------------------------------------------------------- 4. project
CURRENT_STEP="project"
if stamp_ok project "$H_PROJ" && installed tethersim; then
    log "project: up to date"
else
    step "project" "$VPY" -m pip install --no-deps --force-reinstall .
    stamp_write project "$H_PROJ"
fi

printf '%s\n' "$H_ALL" >"$STAMP"
log "done: $VENV is ready (python: $VPY; the tools' output: $SETUP_LOG)"
