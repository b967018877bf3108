#!/usr/bin/env bash
# API checks that need the Python tools and a live server: the OpenAPI validator on
# the committed spec, hadolint on the Dockerfile, and a bounded schemathesis run against
# the real server on 127.0.0.1 (a free port, stopped at the end).
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
py="$(scripts/setup-python.sh)"
bin="$(dirname "$py")"
SEAD_ORT_LIB="$(scripts/fetch-onnxruntime.sh)"
export SEAD_ORT_LIB

echo "-- openapi-spec-validator"
"$bin/openapi-spec-validator" openapi/openapi.json
echo "-- hadolint"
"$bin/hadolint" Dockerfile && echo "Dockerfile: ok"

echo "-- schemathesis"
cargo build --locked --quiet
port=$("$py" -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
./target/debug/sead-planner serve --addr "127.0.0.1:$port" --drain-s 0 >/tmp/sead-schemathesis-server.log 2>&1 &
server=$!
trap 'kill $server 2>/dev/null || true' EXIT
for _ in $(seq 100); do
  ./target/debug/sead-planner healthcheck --url "http://127.0.0.1:$port/readyz" 2>/dev/null && break
  sleep 0.2
done
# positive_data_acceptance is excluded: a schema-valid situation can still be invalid
# (a UAV inside a SAM's range at t = 0, the wrong unit count for the scenario), which
# JSON Schema cannot express; the API answers those with the documented 422.
timeout 600 "$bin/schemathesis" run openapi/openapi.json --url "http://127.0.0.1:$port" \
  --max-examples 50 --workers 2 --seed 1 --exclude-checks positive_data_acceptance
