#!/usr/bin/env bash
# Installs what benches/mitsuba/ needs, idempotently:
#   * Mitsuba 3.9.1 (and its Dr.Jit) from PyPI, plus numpy for the comparison scripts;
#   * Debian's libllvm19, which the llvm_* variants JIT through.
# Then checks that the variants llvm_ad_rgb and scalar_rgb load, and prints the line that
# exports DRJIT_LIBLLVM_PATH (the libLLVM.so.19.1 of libllvm19, found with dpkg -L).
#
#   bash benches/mitsuba/install.sh
#   eval "$(bash benches/mitsuba/install.sh | tail -n 1)"    # ... and export it in this shell
#
# The scripts in this folder find libLLVM themselves (mitsuba_env.py), so the export is only
# needed for using Mitsuba by hand.
set -euo pipefail

PY=${PYTHON:-python3}

have_py() { "$PY" -c "import $1" >/dev/null 2>&1; }

if ! "$PY" -c 'import mitsuba, sys; sys.exit(0 if mitsuba.__version__ == "3.9.1" else 1)' >/dev/null 2>&1; then
    "$PY" -m pip install --quiet 'mitsuba==3.9.1'
fi
have_py numpy || "$PY" -m pip install --quiet numpy

if ! dpkg -s libllvm19 >/dev/null 2>&1; then
    if [ "$(id -u)" -ne 0 ]; then SUDO=sudo; else SUDO=; fi
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq libllvm19
fi

LIB=$(dpkg -L libllvm19 | grep -E '/libLLVM\.so\.19\.1$' | head -n 1)
if [ -z "$LIB" ] || [ ! -e "$LIB" ]; then
    echo "install.sh: libllvm19 is installed but libLLVM.so.19.1 was not found in dpkg -L libllvm19" >&2
    exit 1
fi
export DRJIT_LIBLLVM_PATH="$LIB"

# Check both variants the benches use.
"$PY" - <<'PY'
import mitsuba as mi
for v in ("llvm_ad_rgb", "scalar_rgb"):
    mi.set_variant(v)
    print(f"mitsuba {mi.__version__}: variant {mi.variant()} ok")
PY
echo "export DRJIT_LIBLLVM_PATH=$LIB"
