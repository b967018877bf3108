# Sourced: `ensure_venv VENV REQUIREMENTS` makes VENV with the pinned REQUIREMENTS
# unless it already has exactly them (a stamp of their hash); idempotent.
ensure_venv() {
  local venv=$1 req=$2
  local stamp="$venv/.requirements.sha256" want
  want=$(sha256sum "$req" | cut -d' ' -f1)
  if ! [ -x "$venv/bin/python" ] || [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
    python3 -m venv "$venv"
    "$venv/bin/python" -m pip install --disable-pip-version-check -q -r "$req"
    echo "$want" > "$stamp"
  fi
}
