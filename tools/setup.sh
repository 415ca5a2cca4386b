#!/usr/bin/env bash
# Set up everything the project needs on a fresh machine: Debian tools that
# the FMU build calls (zip, a C compiler), then .venv with pinned Python
# packages and rumoca, which pip compiles from source with cargo.
set -euo pipefail
cd "$(dirname "$0")/.."

RUMOCA_VERSION="${RUMOCA_VERSION:-0.9.20}"
PYTHON="${PYTHON:-python3}"

say() { printf 'setup: %s\n' "$*"; }

missing=()
command -v zip >/dev/null 2>&1 || missing+=(zip)
command -v cc >/dev/null 2>&1 || missing+=(gcc)
# ecospy (the Ecos co-simulation engine the exchange tests run) loads Intel TBB's libtbb.so.12.
"$PYTHON" -c "import ctypes; ctypes.CDLL('libtbb.so.12')" 2>/dev/null || missing+=(libtbb12)
# make report prints its HTML (MathML formulas) to PDF with headless Chromium: ~1-2 minutes to install, once.
command -v chromium >/dev/null 2>&1 || missing+=(chromium)
# The 3D viewer's three.js comes from the npm registry (tools/vendor_three.sh, below).
command -v npm >/dev/null 2>&1 || missing+=(npm)
if [ ${#missing[@]} -gt 0 ]; then
  if [ "$(id -u)" -ne 0 ]; then
    say "needs the Debian packages ${missing[*]}; run: sudo apt-get update && sudo apt-get install -y ${missing[*]}" >&2
    exit 1
  fi
  say "installing Debian packages ${missing[*]} (apt-get)"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >/dev/null
fi
if [ ! -x .venv/bin/python ]; then
  say "creating .venv with $($PYTHON --version)"
  "$PYTHON" -m venv .venv
fi
say "installing pinned Python packages (requirements.txt, constraints.txt)"
.venv/bin/python -m pip install -q --disable-pip-version-check -r requirements.txt -c constraints.txt

if ! .venv/bin/python -c "import rumoca, importlib.metadata as m; assert m.version('rumoca') == '${RUMOCA_VERSION}'" 2>/dev/null; then
  if ! command -v cargo >/dev/null 2>&1 && ! ls "${PIP_CACHE_DIR:-$HOME/.cache/pip}"/wheels/*/*/*/*/rumoca-"${RUMOCA_VERSION}"-*.whl >/dev/null 2>&1; then
    say "cargo (Rust) is needed to build rumoca==${RUMOCA_VERSION} from source; install it with rustup, then run 'make setup' again" >&2
    exit 1
  fi
  say "installing rumoca==${RUMOCA_VERSION}: pip compiles it from its Rust sources with cargo;"
  say "the first time this takes about 15-25 minutes on 2 cores (pip caches the wheel for later set-ups)"
  # A lighter release profile roughly halves the compile time; the compiler
  # it produces compiles this project's models in well under a second.
  CARGO_PROFILE_RELEASE_LTO=off CARGO_PROFILE_RELEASE_OPT_LEVEL=1 CARGO_PROFILE_RELEASE_CODEGEN_UNITS=64 \
    .venv/bin/python -m pip install --disable-pip-version-check --progress-bar off "rumoca==${RUMOCA_VERSION}"
fi
# three.js for the 3D viewer pages, one pinned version (npm pack; cosim/figures/vendor/, git-ignored).
bash tools/vendor_three.sh
# The project itself, editable, for the console script `hexapod-cosim` (the same as `python -m cosim`).
.venv/bin/python -m pip install -q --disable-pip-version-check --no-deps -e .
say "done: $(.venv/bin/python -c 'import importlib.metadata as m; print(", ".join(f"{p} {m.version(p)}" for p in ("rumoca","fmpy","numpy","scipy","control","matplotlib")))')"
