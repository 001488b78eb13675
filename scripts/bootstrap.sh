#!/usr/bin/env bash
# Idempotent bootstrap of the qcbrl development environment (run by every `make` target).
#
#   1. .venv            python3 -m venv; pip install -c requirements/constraints.txt
#                       -r requirements/base.in [-r requirements/extra.in]; CMake path patch
#   2. editable         pip install --no-deps -e src/<pkg> for every Python package in src/
#   3. ros2_ws          colcon build (all packages, isolated install in ros2_ws/install), then
#                       qcbrl_interfaces installed into the venv prefix as well, so that
#                       `import qcbrl_interfaces.msg` works from .venv/bin/python with nothing sourced
#   4. chromium         Debian's chromium for the report's browser test, when missing and root
#
# Each step records a content hash of its inputs in .stamps/ and is skipped while that hash (and
# the previous step's) is unchanged and its outputs exist, so a run with nothing changed costs well
# under a second. Environment: PYTHON (default python3) makes the venv.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

PYTHON="${PYTHON:-python3}"
VENV="$ROOT/.venv"
VPY="$VENV/bin/python"
STAMPS="$ROOT/.stamps"
WS="$ROOT/ros2_ws"

log() { printf '[bootstrap] %s\n' "$*" >&2; }
die() { printf '[bootstrap] error: %s\n' "$*" >&2; exit 1; }

# hash_of FILE... : one hash over the names and contents of the existing FILEs (missing ones count
# by name only, so creating or deleting an input also changes the hash).
hash_of() {
  local f
  for f in "$@"; do
    if [[ -f "$f" ]]; then
      printf '%s %s\n' "$f" "$(sha256sum <"$f" | cut -c1-64)"
    else
      printf '%s missing\n' "$f"
    fi
  done | sha256sum | cut -c1-64
}

stamp_ok() { [[ -f "$STAMPS/$1" && "$(cat "$STAMPS/$1")" == "$2" ]]; }
stamp_set() { mkdir -p "$STAMPS"; printf '%s\n' "$2" >"$STAMPS/$1"; }

# Python packages (setup.py) and all ament packages (package.xml) under src/.
mapfile -t PY_PKGS < <(find src -mindepth 2 -maxdepth 2 -name setup.py -printf '%h\n' | sort)
mapfile -t ALL_PKGS < <(find src -mindepth 2 -maxdepth 2 -name package.xml -printf '%h\n' | sort)

# --- 0. tools the build needs from the system ------------------------------------------------
need_tools() {
  local missing=() t
  for t in cmake make gcc g++; do command -v "$t" >/dev/null || missing+=("$t"); done
  if ((${#missing[@]})); then
    if [[ $(id -u) == 0 ]] && command -v apt-get >/dev/null; then
      log "installing build tools from Debian (${missing[*]} missing)"
      apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
        cmake make gcc g++ >/dev/null
    else
      die "missing ${missing[*]}; install cmake, make, gcc and g++ (Debian: build-essential cmake)"
    fi
  fi
  # Headless MuJoCo rendering (MUJOCO_GL=egl) needs Mesa's EGL and its software rasteriser.
  if ! ldconfig -p | grep -q 'libEGL_mesa.so.0'; then
    if [[ $(id -u) == 0 ]] && command -v apt-get >/dev/null; then
      log "installing Mesa EGL from Debian (headless rendering)"
      apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
        libegl1 libegl-mesa0 libgl1-mesa-dri libgl1 >/dev/null
    else
      log "warning: Mesa EGL (libegl-mesa0, libgl1-mesa-dri) missing: camera rendering will fail"
    fi
  fi
}

# A real browser for the run report's test (tests/bringup/test_report.py): Debian's chromium,
# installed only when missing and only as root; without it that test is skipped, said why.
need_browser() {
  if ! command -v chromium >/dev/null; then
    if [[ $(id -u) == 0 ]] && command -v apt-get >/dev/null; then
      log "installing chromium from Debian (the report page's browser test)"
      { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
          chromium chromium-driver >/dev/null; } ||
        log "warning: chromium could not be installed: the report's browser test will be skipped"
    else
      log "note: no chromium and not root: the report's browser test will be skipped"
    fi
  fi
}

# --- 1. venv + pinned dependencies -------------------------------------------------------------
REQS=(requirements/constraints.txt requirements/base.in requirements/extra.in
      scripts/patch_ament_cmake.py)
DEPS_KEY="$(hash_of "${REQS[@]}")"
if [[ -x "$VPY" ]]; then
  DEPS_KEY="$DEPS_KEY-$(readlink -f "$VPY")"
fi
if ! [[ -x "$VPY" ]] || ! stamp_ok deps "$DEPS_KEY"; then
  if ! [[ -x "$VPY" ]]; then
    log "creating $VENV with $("$PYTHON" --version 2>&1)"
    "$PYTHON" -m venv "$VENV"
    DEPS_KEY="$(hash_of "${REQS[@]}")-$(readlink -f "$VPY")"
  fi
  # Editable installs of setup.py-only packages must use PEP 660 (a wheel), not `setup.py develop`:
  # develop honours setup.cfg's [develop] script_dir and would hide .venv/bin/qcbrl.
  printf '[install]\nuse-pep517 = true\n' >"$VENV/pip.conf"
  log "installing pinned dependencies (first time: a few minutes)"
  extra=()
  if [[ -f requirements/extra.in ]] && grep -qvE '^\s*(#|$)' requirements/extra.in; then
    extra=(-r requirements/extra.in)
  fi
  "$VPY" -m pip install -q --disable-pip-version-check \
    -c requirements/constraints.txt -r requirements/base.in "${extra[@]}"
  "$VPY" scripts/patch_ament_cmake.py
  rm -f "$STAMPS/editable" "$STAMPS/colcon"
  stamp_set deps "$DEPS_KEY"
fi

# --- 2. editable installs of our Python packages -------------------------------------------------
meta=()
for p in "${PY_PKGS[@]}"; do meta+=("$p/setup.py" "$p/setup.cfg" "$p/package.xml" "$p/pyproject.toml"); done
EDIT_KEY="$DEPS_KEY-$(hash_of "${meta[@]}")"
if ! stamp_ok editable "$EDIT_KEY" || ! [[ -x "$VENV/bin/qcbrl" ]]; then
  log "installing ${PY_PKGS[*]##*/} (editable)"
  args=()
  for p in "${PY_PKGS[@]}"; do args+=(-e "$p"); done
  "$VPY" -m pip install -q --disable-pip-version-check --no-deps --no-build-isolation \
    --use-pep517 "${args[@]}"
  rm -f "$STAMPS/colcon"
  stamp_set editable "$EDIT_KEY"
fi

# --- 3. colcon build of ros2_ws --------------------------------------------------------------
[[ -L "$WS/src" ]] || { mkdir -p "$WS"; ln -sfn ../src "$WS/src"; }
# Inputs that change what colcon installs: package metadata and everything of the interface
# packages (ament_cmake). Python sources are not inputs: the executables in ros2_ws/install run
# with the venv's Python, which imports our packages from src/ through the editable installs.
build_inputs=("${meta[@]}")
for p in "${ALL_PKGS[@]}"; do
  if [[ ! -f "$p/setup.py" ]]; then
    mapfile -t -O "${#build_inputs[@]}" build_inputs < <(find "$p" -type f | sort)
  else
    mapfile -t -O "${#build_inputs[@]}" build_inputs < <(find "$p/resource" -type f 2>/dev/null | sort)
  fi
done
COLCON_KEY="$EDIT_KEY-$(hash_of "${build_inputs[@]}")"
built() {
  local p
  for p in "${ALL_PKGS[@]}"; do
    [[ -f "$WS/install/${p##*/}/share/${p##*/}/package.xml" ]] || return 1
  done
  [[ ! -d src/qcbrl_interfaces ]] || "$VPY" - <<'EOF' 2>/dev/null
import importlib.util, sys
sys.exit(importlib.util.find_spec("qcbrl_interfaces.msg") is None)
EOF
}
if ! stamp_ok colcon "$COLCON_KEY" || ! built; then
  need_tools
  log "colcon build in ros2_ws (${#ALL_PKGS[@]} packages)"
  (
    cd "$WS"
    export PATH="$VENV/bin:$PATH"
    export AMENT_PREFIX_PATH="$VENV" CMAKE_PREFIX_PATH="$VENV"
    unset COLCON_PREFIX_PATH PYTHONPATH
    # colcon-notification's desktop notifications and the terminal title need a desktop.
    "$VENV/bin/colcon" --log-base log build --base-paths src \
      --event-handlers console_stderr- desktop_notification- terminal_title- \
      --cmake-args -DPython3_EXECUTABLE="$VPY" -DBUILD_TESTING=OFF
  ) || die "colcon build failed; logs in ros2_ws/log/latest_build/"
  if [[ -d "$WS/build/qcbrl_interfaces" ]]; then
    # The messages' Python modules and C libraries into the venv prefix (lib/ is on the
    # LD_LIBRARY_PATH that the ROS wheels' bootstrapper sets): importable with nothing sourced.
    rm -rf "$VENV/lib/python3."*/site-packages/qcbrl_interfaces "$VENV/share/qcbrl_interfaces"
    cmake --install "$WS/build/qcbrl_interfaces" --prefix "$VENV" >/dev/null
  fi
  stamp_set colcon "$COLCON_KEY"
fi

# --- 4. the browser of the report test (only when missing) --------------------------------------
need_browser
