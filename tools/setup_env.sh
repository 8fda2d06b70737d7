#!/usr/bin/env bash
# Make the checkout ready to run: ./.venv with the pinned requirements, the wheels' CMake exports
# repaired, and the colcon workspace built. Each step is skipped when its inputs are unchanged,
# so a second run is a fast no-op. Writes only inside the checkout (and its .venv).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
venv="$root/.venv"
python="${PYTHON:-python3.11}"

stamp_of() { sha256sum "$@" | sha256sum | cut -d' ' -f1; }

# 1. Virtual environment with the pinned requirements (re-installed when requirements.txt changes).
req_stamp="$(stamp_of requirements.txt)"
if [ ! -x "$venv/bin/python" ] || [ "$(cat "$venv/.requirements-stamp" 2>/dev/null)" != "$req_stamp" ]; then
  echo "setup: installing the pinned requirements into $venv (first run takes a few minutes)"
  command -v "$python" >/dev/null || { echo "setup: $python not found; set PYTHON=/path/to/python3.11" >&2; exit 1; }
  [ -x "$venv/bin/python" ] || "$python" -m venv "$venv"
  "$venv/bin/python" -m pip install --no-cache-dir --disable-pip-version-check -q -r requirements.txt
  echo "$req_stamp" > "$venv/.requirements-stamp"
fi

# 2. The wheels' exported CMake targets name the wheel builder's include paths; repair them.
"$venv/bin/python" tools/fix_wheel_cmake_exports.py

# 3. colcon build, skipped when no package source changed since the last successful build.
# (A tracked file deleted in the working tree is not hashed: it is gone from the build too.)
src_stamp="$(git ls-files -co --exclude-standard -- 'pneumatic_joint_*' | LC_ALL=C sort \
  | while IFS= read -r f; do if [ -e "$f" ]; then printf '%s\n' "$f"; fi; done \
  | xargs -d '\n' sha256sum | sha256sum | cut -d' ' -f1)"
if [ "$(cat install/.source-stamp 2>/dev/null)" != "$src_stamp" ]; then
  echo "setup: colcon build"
  # shellcheck disable=SC1091
  source "$venv/bin/activate"
  export AMENT_PREFIX_PATH="$VIRTUAL_ENV" CMAKE_PREFIX_PATH="$VIRTUAL_ENV"
  mkdir -p log
  colcon --log-base log build --event-handlers console_cohesion- desktop_notification- \
    --cmake-args -DBUILD_TESTING=OFF -DPython3_EXECUTABLE="$venv/bin/python" > log/colcon-build.txt 2>&1 \
    || { mkdir -p log; tail -n 40 log/colcon-build.txt >&2; echo "setup: colcon build failed (log/colcon-build.txt)" >&2; exit 1; }
  echo "$src_stamp" > install/.source-stamp
fi
