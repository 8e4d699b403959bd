"""Imports Mitsuba 3 with its LLVM backend found: sets DRJIT_LIBLLVM_PATH (unless already set)
to Debian's libLLVM.so.19.1 from the libllvm19 package (benches/mitsuba/install.sh installs
both), then imports mitsuba and drjit. Shared by the scripts of this folder."""

import glob
import os
import subprocess
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", ".."))


def find_libllvm():
    try:
        out = subprocess.run(["dpkg", "-L", "libllvm19"], capture_output=True, text=True,
                             check=True).stdout
        for line in out.splitlines():
            if line.endswith("/libLLVM.so.19.1") and os.path.exists(line):
                return line
    except (OSError, subprocess.CalledProcessError):
        pass
    hits = glob.glob("/usr/lib/*/libLLVM.so.19.1")
    return hits[0] if hits else None


def load(variant="llvm_ad_rgb", threads=None):
    """Returns (mi, dr) with `variant` set; exits with a one-line message (status 3) if Mitsuba
    or libLLVM is missing."""
    if "DRJIT_LIBLLVM_PATH" not in os.environ:
        lib = find_libllvm()
        if lib is None and variant.startswith("llvm"):
            print("libLLVM.so.19.1 not found: run benches/mitsuba/install.sh", file=sys.stderr)
            sys.exit(3)
        if lib is not None:
            os.environ["DRJIT_LIBLLVM_PATH"] = lib
    try:
        import drjit as dr
        import mitsuba as mi
    except ImportError as e:
        print(f"mitsuba is not installed ({e}): run benches/mitsuba/install.sh", file=sys.stderr)
        sys.exit(3)
    mi.set_variant(variant)
    if threads is not None:
        dr.set_thread_count(threads)
    return mi, dr


def rows_and_binary(spec, known, veach):
    """The rows named in `spec` ("a,b") after checking each is in `known`, and that veach's
    binary exists; exits with a one-line message otherwise. Shared by bench.py and samplers.py."""
    rows = [r for r in spec.split(",") if r]
    for r in rows:
        if r not in known:
            sys.exit(f"unknown row {r!r} (rows: {', '.join(known)})")
    if not os.path.exists(veach):
        sys.exit(f"{veach} not found: cargo build --release --bin veach")
    return rows
