#!/usr/bin/env bash
# Browser test of the planning page (tests/browser/planning-page.mjs): Debian's Chromium
# driven by playwright-core from npm, against the real server with the shipped models on
# a free 127.0.0.1 port. Installs Chromium (apt, as root) and playwright-core (npm ci)
# when missing. Screenshots land in docs/screenshots/.
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"
if [ ! -x /usr/bin/chromium ]; then
  if [ "$(id -u)" = 0 ]; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends chromium >/dev/null
  else
    echo "browser-test: needs Debian's chromium (sudo apt-get install chromium)" >&2
    exit 1
  fi
fi
(cd tests/browser && npm ci --no-audit --no-fund --silent)
SEAD_ORT_LIB="$(scripts/fetch-onnxruntime.sh)"
export SEAD_ORT_LIB
cargo build --locked --quiet
. scripts/lib/serve-bg.sh
port=$(free_port)
serve_bg ./target/debug/sead-planner "$port" /tmp/sead-browser-server.log --drain-s 0
BASE_URL="http://127.0.0.1:$port" node tests/browser/planning-page.mjs
