# Sourced by the experiment scripts (experiments.sh, learn-experiments.sh,
# learn-ablation.sh, learn-probes.sh).
# `private_bin DIR` builds the release binary and copies it to DIR/sead-planner, so that
# rebuilding while the runs go on cannot swap it under them; sets `bin` to the copy.
# `run_list FILE JOBS LOG` runs FILE's command lines, JOBS at a time, stderr to LOG.
# `seeds PREFIX` prints PREFIX/seed1..3 that finished (hold a policy.json), comma-separated.

private_bin() {
  mkdir -p "$1"
  cargo build --release --locked --quiet
  cp target/release/sead-planner "$1/sead-planner"
  bin=./$1/sead-planner
}

run_list() {
  xargs -P "$2" -I{} sh -c "{} 2>>$3" <"$1"
}

seeds() {
  local d=() s
  for s in 1 2 3; do [ -f "$1/seed$s/policy.json" ] && d+=("$1/seed$s"); done
  (IFS=,; echo "${d[*]}")
}
