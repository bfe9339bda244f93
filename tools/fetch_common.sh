# What tools/fetch_volumes.sh and tools/fetch_meshes.sh share: sourced, not run. The caller
# sets FETCH_NAME (its name, for messages) before sourcing.

die() {
    echo "${FETCH_NAME:-fetch}: $*" >&2
    exit 1
}

sha256_of() {
    if command -v sha256sum >/dev/null 2>&1; then
        sha256sum "$1" | cut -d' ' -f1
    else
        shasum -a 256 "$1" | cut -d' ' -f1
    fi
}

command -v sha256sum >/dev/null 2>&1 || command -v shasum >/dev/null 2>&1 ||
    die "neither sha256sum nor shasum found (needed to check the downloads)"

# pip as a module of the python3 on PATH when it has one, else a pip on PATH; looked for
# only when a download is needed (starting Python is the slow part of a no-op run).
pip_cmd=()
find_pip() {
    if command -v python3 >/dev/null 2>&1 && python3 -m pip --version >/dev/null 2>&1; then
        pip_cmd=(python3 -m pip)
    elif command -v pip3 >/dev/null 2>&1; then
        pip_cmd=(pip3)
    elif command -v pip >/dev/null 2>&1; then
        pip_cmd=(pip)
    else
        die "pip not found (python3 -m pip, pip3, pip): needed to download $1"
    fi
}

# pip_download SPEC DIR FILE FILE_SHA BINARY_FLAG LOG: `pip download --no-deps` of SPEC into
# DIR (BINARY_FLAG: --only-binary=:all: for a wheel, --no-binary=:all: for an sdist), which
# must produce FILE with the SHA-256 FILE_SHA; any failure stops the script saying which.
pip_download() {
    local spec="$1" dir="$2" file="$3" file_sha="$4" flag="$5" log="$6"
    ((${#pip_cmd[@]})) || find_pip "$spec"
    if ! "${pip_cmd[@]}" download --no-deps "$flag" --disable-pip-version-check \
        --dest "$dir" "$spec" >"$log" 2>&1; then
        die "pip download $spec failed (no network?): $(grep -v '^[[:space:]]*$' "$log" | tail -n 1)"
    fi
    [[ -f "$dir/$file" ]] || die "pip download $spec did not produce $file"
    local got
    got="$(sha256_of "$dir/$file")"
    [[ "$got" == "$file_sha" ]] || die "SHA-256 mismatch for $file: got $got, want $file_sha"
}
