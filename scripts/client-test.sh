#!/usr/bin/env bash
# Typed clients, as a front end would use them: generated from the committed OpenAPI
# document (openapi-typescript + openapi-fetch, compiled under TypeScript `strict`;
# openapi-python-client), each planning through the real server with the shipped
# models on a free 127.0.0.1 port, with authentication on. npm and PyPI only.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
py="$(scripts/setup-python.sh)"
bin="$(dirname "$py")"
SEAD_ORT_LIB="$(scripts/fetch-onnxruntime.sh)"
export SEAD_ORT_LIB
# The generated Python package (serve_bg's EXIT trap, set below, stops the server; this
# folder is removed at the end).
out=$(mktemp -d)

echo "-- generating the clients from openapi/openapi.json"
(cd tests/clients && npm ci --no-audit --no-fund --silent)
(cd tests/clients && rm -rf generated build && mkdir generated &&
  npx --no-install openapi-typescript ../../openapi/openapi.json -o generated/api.d.ts >/dev/null)
# `--meta none`: just the package; the post-generation formatter (ruff) is not needed.
"$bin/openapi-python-client" generate --path openapi/openapi.json --output-path "$out/sead_client" \
  --meta none >/dev/null 2>"$out/generate.log" || { cat "$out/generate.log" >&2; exit 1; }
echo "-- compiling the TypeScript client (strict)"
(cd tests/clients && npx --no-install tsc -p tsconfig.json)

cargo build --locked --quiet
. scripts/lib/serve-bg.sh
port=$(free_port)
TOKEN="client-test-$(date +%s%N)"
serve_bg ./target/debug/sead-planner "$port" /tmp/sead-client-server.log --drain-s 0 --auth-token "$TOKEN"
export BASE_URL="http://127.0.0.1:$port" TOKEN
echo "-- planning through each client"
(cd tests/clients && node build/plan.js)
"$py" tests/clients/plan_client.py "$out"
rm -rf "$out"
echo "client-test ok"
