#!/usr/bin/env bash
# Installs pycachesim 0.3.1 (RRZE-HPC, AGPL-3.0; https://github.com/RRZE-HPC/pycachesim), the
# independent cache simulator crates/tex_cli/tests/pycachesim.rs checks our miss counts
# against (docs/ARCHITECTURE.md 12, "Against pycachesim"), into the git-ignored venv
# data/pycachesim/ (tools/pycachesim_check.py runs with its python). Pinned by version and
# by the SHA-256 of its sdist, built from source (C backend: needs a C compiler, the Python
# headers of the python3 on PATH, and pip's isolated build fetches setuptools and wheel).
#
# A venv that already imports cachesim 0.3.1 is left alone. Any failure (no python3, no
# network, a hash mismatch, a failed build) stops the script with one line saying what failed.
#
# Usage: tools/fetch_pycachesim.sh           (from anywhere; paths are repo-relative)
#        FETCH_WHEEL_DIR=/some/dir ...       use the sdist already downloaded there when
#                                            its hash is right (offline machines)
set -euo pipefail

FETCH_NAME=fetch_pycachesim.sh
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck source=tools/fetch_common.sh
source "$root/tools/fetch_common.sh"

venv="$root/data/pycachesim"
spec="pycachesim==0.3.1"
sdist="pycachesim-0.3.1.tar.gz"
sdist_sha="1d84977a2b8873e537b9e589f484faec42a9323bb6526ce279d0798a54f35c5a"
py="$venv/bin/python"

if [[ -x "$py" ]] && "$py" -c 'import cachesim, sys; sys.exit(cachesim.__version__ != "0.3.1")' 2>/dev/null; then
    exit 0
fi
command -v python3 >/dev/null 2>&1 || die "python3 not found: needed for the venv $venv"

tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT
if [[ -n "${FETCH_WHEEL_DIR:-}" && -f "$FETCH_WHEEL_DIR/$sdist" \
    && "$(sha256_of "$FETCH_WHEEL_DIR/$sdist")" == "$sdist_sha" ]]; then
    cp "$FETCH_WHEEL_DIR/$sdist" "$tmp/"
else
    pip_download "$spec" "$tmp" "$sdist" "$sdist_sha" --no-binary=:all: "$tmp/download.log"
fi
rm -rf "$venv"
python3 -m venv "$venv" >"$tmp/venv.log" 2>&1 ||
    die "python3 -m venv $venv failed: $(grep -v '^[[:space:]]*$' "$tmp/venv.log" | tail -n 1)"
# pip's isolated build takes setuptools and wheel from the index; the sdist needs nothing else.
"$py" -m pip install --disable-pip-version-check --no-deps "$tmp/$sdist" >"$tmp/install.log" 2>&1 ||
    die "building $sdist failed (C compiler, Python headers, network for setuptools?): $(grep -i 'error' "$tmp/install.log" | head -n 1)"
"$py" -c 'import cachesim.backend' 2>/dev/null || die "$venv: cachesim installed but its C backend does not import"
echo "$FETCH_NAME: pycachesim 0.3.1 in data/pycachesim"
