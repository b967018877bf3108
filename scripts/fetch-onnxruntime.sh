#!/usr/bin/env bash
# Fetches ONNX Runtime's shared library from the PyPI `onnxruntime` wheel (the only
# place it is taken from: no CDN, no build-time download), checks the wheel's SHA-256
# and extracts libonnxruntime.so into .cache/onnxruntime/ (git-ignored). Idempotent.
# Prints the library's path. Used by the README's commands, CI and the Dockerfile.
set -euo pipefail

ORT_VERSION=1.31.1
WHEEL="onnxruntime-${ORT_VERSION}-cp311-cp311-manylinux_2_28_x86_64.whl"
WHEEL_SHA256=5752bd508126ae7c49894d3b9d2e83f0c3d487319246d04c444b393308d7ad7f

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
dest="${SEAD_CACHE_DIR:-$root/.cache}/onnxruntime"
lib="$dest/libonnxruntime.so"

if [ -f "$lib" ] && [ "$(cat "$dest/VERSION" 2>/dev/null)" = "$ORT_VERSION" ]; then
  echo "$lib"
  exit 0
fi

if [ "$(uname -m)" != "x86_64" ]; then
  echo "fetch-onnxruntime: only the x86_64 wheel is pinned; this machine is $(uname -m)" >&2
  exit 1
fi

mkdir -p "$dest/wheel"
if [ ! -f "$dest/wheel/$WHEEL" ]; then
  # The platform/ABI flags pin the one wheel whatever Python runs pip.
  python3 -m pip download "onnxruntime==${ORT_VERSION}" --no-deps --only-binary=:all: \
    --python-version 3.11 --implementation cp --abi cp311 --platform manylinux_2_28_x86_64 \
    --disable-pip-version-check -q -d "$dest/wheel" >&2
fi
echo "${WHEEL_SHA256}  $dest/wheel/$WHEEL" | sha256sum -c --quiet - >&2 || {
  echo "fetch-onnxruntime: checksum mismatch for $WHEEL; deleting it" >&2
  rm -f "$dest/wheel/$WHEEL"
  exit 1
}

python3 - "$dest/wheel/$WHEEL" "$lib" "$ORT_VERSION" <<'PY'
import shutil, sys, zipfile
wheel, out, version = sys.argv[1:]
member = f"onnxruntime/capi/libonnxruntime.so.{version}"
with zipfile.ZipFile(wheel) as z, z.open(member) as src, open(out + ".tmp", "wb") as dst:
    shutil.copyfileobj(src, dst)
shutil.move(out + ".tmp", out)
PY
echo "$ORT_VERSION" > "$dest/VERSION"
rm -rf "$dest/wheel"
echo "$lib"
