#!/usr/bin/env bash
# Soak test (issue "Hardening"): the real server under a 512 file-descriptor limit,
# mixed good and bad load, a method flood, a slowloris of 600 connections, a flood of
# 600 slow bodies and a SIGTERM mid-load, on 127.0.0.1 only; about 80 s, stops by
# itself. scripts/soak.py drives it and says what it asserts. SEAD_BIN picks the build
# (default: the debug build, which CI has already made; the limits and drain behave
# the same in every build).
# Usage: scripts/soak-test.sh
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
SEAD_ORT_LIB="$(scripts/fetch-onnxruntime.sh)"
export SEAD_ORT_LIB
bin="${SEAD_BIN:-./target/debug/sead-planner}"
[ -n "${SEAD_BIN:-}" ] || cargo build --locked --quiet
. scripts/lib/serve-bg.sh
port=$(free_port)
health_port=$(free_port)
log=/tmp/sead-soak-server.log
# The descriptor limit of the issue's report; the connection cap follows it.
header_timeout=2
body_timeout=3
SEAD_LOG_FORMAT=human prlimit --nofile=512:512 "$bin" serve --addr "127.0.0.1:$port" --drain-s 2 \
  --header-timeout-s "$header_timeout" --idle-timeout-s 5 --max-in-flight 64 \
  --body-timeout-s "$body_timeout" --health-addr "127.0.0.1:$health_port" >"$log" 2>&1 &
server=$!
trap 'kill $server 2>/dev/null || true' EXIT
for _ in $(seq 100); do
  "$bin" healthcheck --url "http://127.0.0.1:$port/readyz" 2>/dev/null && break
  sleep 0.2
done
set +e
timeout 150 python3 scripts/soak.py "$port" "$server" "$log" "$header_timeout" "$health_port" "$body_timeout"
status=$?
wait "$server"
code=$?
set -e
echo "== server exit code: $code; log lines: $(wc -l <"$log"), of which ERROR: $(grep -c ERROR "$log" || true)"
if [ "$status" -ne 0 ]; then
  tail -20 "$log"
  exit "$status"
fi
if [ "$code" -ne 0 ]; then
  echo "soak: the server exited with $code" >&2
  exit 1
fi
