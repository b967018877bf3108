#!/usr/bin/env bash
# Creates .cache/venv with the pinned Python tools the tests and CI use (the PyPI
# `onnx` checker; the OpenAPI validator and schemathesis once the service exists).
# Idempotent. Prints the venv's python.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
venv="${SEAD_CACHE_DIR:-$root/.cache}/venv"
req="$root/scripts/requirements-dev.txt"
stamp="$venv/.requirements.sha256"
want=$(sha256sum "$req" | cut -d' ' -f1)
if [ -x "$venv/bin/python" ] && [ "$(cat "$stamp" 2>/dev/null)" = "$want" ]; then
  echo "$venv/bin/python"
  exit 0
fi
python3 -m venv "$venv"
"$venv/bin/python" -m pip install --disable-pip-version-check -q -r "$req" >&2
echo "$want" > "$stamp"
echo "$venv/bin/python"
