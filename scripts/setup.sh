#!/usr/bin/env bash
# One-command set-up on a fresh Debian 12 machine (run as root, or with sudo available).
#   bash scripts/setup.sh          runtime: system packages + .venv with the lrsm CLI
#   bash scripts/setup.sh --test   also the test tools (pytest, Playwright + Debian's Chromium)
# Idempotent: re-running skips what is already in place.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
WITH_TEST=0
for a in "$@"; do
  case "$a" in
    --test) WITH_TEST=1 ;;
    *) echo "setup.sh: unknown option '$a' (use --test)" >&2; exit 2 ;;
  esac
done

SUDO=""
if [ "$(id -u)" != 0 ]; then SUDO="sudo"; fi
APT_UPDATED=0
apt_install() {
  if [ $APT_UPDATED = 0 ]; then $SUDO apt-get update -qq; APT_UPDATED=1; fi
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "$@" >/dev/null
}
have_pkg() { dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q "install ok installed"; }

# Mitsuba's llvm_ad_rgb variant needs libLLVM >= 16 (Debian 12 ships 14/15 by default).
if ! ls /usr/lib/x86_64-linux-gnu/libLLVM*.so.1[6-9]* /usr/lib/x86_64-linux-gnu/libLLVM.so.[2-9][0-9]* >/dev/null 2>&1 \
   && ! have_pkg libllvm19; then
  echo "setup: installing libllvm19 (Mitsuba/Dr.Jit LLVM backend)"
  apt_install libllvm19
fi
# Mesa EGL + llvmpipe for headless OpenGL 4.5 (normally already on the machine).
if ! have_pkg libegl-mesa0 || ! have_pkg libgl1-mesa-dri; then
  echo "setup: Mesa EGL/llvmpipe missing; installing libegl-mesa0 libgl1-mesa-dri"
  apt_install libegl-mesa0 libgl1-mesa-dri libegl1
fi
if [ $WITH_TEST = 1 ] && ! command -v chromium >/dev/null 2>&1; then
  echo "setup: installing Debian's chromium for the browser test of the HTML report"
  apt_install chromium
fi
if [ $WITH_TEST = 1 ]; then
  # The report's browser test drives this Chromium through Playwright (executable_path=/usr/bin/chromium);
  # never `playwright install`: no browser is downloaded.
  CHROMIUM_VERSION=$(chromium --version 2>/dev/null || true)
  [[ "$CHROMIUM_VERSION" == *Chromium* ]] \
    || { echo "setup: 'chromium --version' failed; the HTML report browser test needs Debian's chromium" >&2; exit 1; }
fi

PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
  echo "setup: creating .venv"
  "$PY" -m venv .venv
fi
EXTRAS="dask"
[ $WITH_TEST = 1 ] && EXTRAS="test,dask"
STAMP=".venv/.lrsm-setup-$(cat pyproject.toml | sha256sum | cut -c1-16)-${EXTRAS//,/-}"
if [ ! -f "$STAMP" ]; then
  echo "setup: installing Python packages into .venv (extras: $EXTRAS)"
  .venv/bin/python -m pip install -q --upgrade pip 2>&1 | grep -v -i "warning" || true
  .venv/bin/python -m pip install -q -e ".[${EXTRAS}]" 2>&1 | grep -v -i "warning" || true
  .venv/bin/python -c "import mitsuba, drjit, moderngl, skimage, colour, pandas, flip_evaluator" \
    || { echo "setup: Python dependencies failed to import" >&2; exit 1; }
  if [ $WITH_TEST = 1 ]; then
    .venv/bin/python -c "import playwright.sync_api" \
      || { echo "setup: the playwright package failed to import" >&2; exit 1; }
  fi
  rm -f .venv/.lrsm-setup-*
  touch "$STAMP"
fi
.venv/bin/python -m harness.envcheck
