# Sourced by the scripts that need a live server (api-checks.sh, browser-test.sh,
# load-test.sh): `serve_bg BIN PORT LOG [serve flags...]` starts `BIN serve` on
# 127.0.0.1:PORT in the background, logging to LOG, sets `server` to its pid, kills it
# when the calling script exits, and waits (up to 20 s) until /readyz answers.
# `free_port` prints a free TCP port on 127.0.0.1.

free_port() {
  python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}

serve_bg() {
  local bin=$1 port=$2 log=$3
  shift 3
  "$bin" serve --addr "127.0.0.1:$port" "$@" >"$log" 2>&1 &
  server=$!
  trap 'kill $server 2>/dev/null || true' EXIT
  for _ in $(seq 100); do
    "$bin" healthcheck --url "http://127.0.0.1:$port/readyz" 2>/dev/null && return 0
    sleep 0.2
  done
  echo "server on port $port did not become ready; its log ($log):" >&2
  tail -20 "$log" >&2
  return 1
}
