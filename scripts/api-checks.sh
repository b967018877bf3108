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
. scripts/lib/serve-bg.sh
port=$(free_port)
serve_bg ./target/debug/sead-planner "$port" /tmp/sead-schemathesis-server.log --drain-s 0
# One worker: with two, CPython 3.11's `ast` module can fail in schemathesis's threads
# ("SystemError: AST constructor recursion depth mismatch", seen once in CI).
# positive_data_acceptance is excluded: a schema-valid situation can still be invalid
# (a UAV inside a SAM's range at t = 0, the wrong unit count for the scenario), which
# JSON Schema cannot express; the API answers those with the documented 422.
# 100 examples per operation: fuzzed plan requests that the schema allows are still
# refused 40-70 % of the time for the reasons above, and with 50 an unlucky seed drew
# no accepted one, which schemathesis reports as a schema mismatch.
# No example database: with the examples an earlier run left in .hypothesis/, a run on a
# developer's tree drew other requests than CI's fresh clone (and once warned where CI
# does not); every run is now the same run.
timeout 600 "$bin/schemathesis" --config-file scripts/schemathesis.toml run openapi/openapi.json --url "http://127.0.0.1:$port" \
  --max-examples 100 --workers 1 --seed 1 --exclude-checks positive_data_acceptance \
  --generation-database none
