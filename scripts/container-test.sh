#!/usr/bin/env bash
# Builds the container image from the project's own Dockerfile and runs it (podman,
# Debian packages only; no Docker engine or registry is reachable here):
#  - a stand-in for debian:12-slim is made with mmdebstrap (minbase, merged /usr, the
#    slim image's path excludes and apt clean-up) and cached in .cache/container/;
#  - the Dockerfile's runtime stage is built as written; only its base image and the
#    build stage's output are substituted: the build stage becomes the binary built
#    here with the Dockerfile's own cargo command, and ONNX Runtime from the script
#    the README uses;
#  - the running image is checked: readiness, a plan of each scenario equal to the
#    binary's own `simulate --json`, a PNG equal to the golden picture, the HEALTHCHECK
#    healthy with the default settings and with another listen address, a non-root
#    user that cannot write to its program or model folders, and a SIGTERM during a
#    plan that lets it finish and exits 0 within the drain plus the request timeout;
#    ONNX Runtime writes nothing under the home;
#  - the Kubernetes manifests of deploy/kubernetes/ validate (kubernetes-validate,
#    strict), and their Deployment runs under `podman kube play` on this image, with
#    its read-only root filesystem: ready on the health listener, and planning.
# Cleans up its containers and images; stops by itself. Needs root (CI runs as root).
# Usage: scripts/container-test.sh
set -euo pipefail
root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
cd "$root"

fail() { echo "container-test: FAILED: $*" >&2; exit 1; }

# catatonit: the pause process of the pods `podman kube play` makes.
missing=""
for tool in podman mmdebstrap runc; do command -v "$tool" >/dev/null || missing=1; done
command -v catatonit >/dev/null || [ -x /usr/libexec/podman/catatonit ] || missing=1
if [ -n "$missing" ]; then
  [ "$(id -u)" = 0 ] || fail "needs podman, runc, mmdebstrap and catatonit (sudo apt-get install podman runc mmdebstrap uidmap catatonit)"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
    podman runc mmdebstrap uidmap catatonit >/dev/null
fi
# runc: crun refuses this machine's hybrid cgroups. Rlimits above the defaults need
# CAP_SYS_RESOURCE, which the session lacks; netavark's networks need iptables.
pm=(podman --runtime runc)
limits=(--ulimit nofile=4096:4096 --ulimit nproc=4096:4096)
run_id="sead-ct-$$"
image="localhost/sead-planner:$run_id"
ctx=$(mktemp -d)
kube_yaml="$ctx/kube.yaml"
cleanup() {
  [ -s "$kube_yaml" ] && "${pm[@]}" kube down "$kube_yaml" >/dev/null 2>&1 || true
  "${pm[@]}" rm -f -t 0 "$run_id-main" "$run_id-default" >/dev/null 2>&1 || true
  "${pm[@]}" rmi -f "$image" >/dev/null 2>&1 || true
  [ -n "${base_image:-}" ] && "${pm[@]}" rmi -f "$base_image" >/dev/null 2>&1 || true
  # The build stage's image (only this run's, by its label).
  "${pm[@]}" image prune -f --filter "label=sead-container-test=$run_id" >/dev/null 2>&1 || true
  rm -rf "$ctx"
}
trap cleanup EXIT
t_start=$(date +%s)

echo "== the stand-in for debian:12-slim (cached in .cache/container/)"
cache=.cache/container
mkdir -p "$cache"
base_tar="$cache/debian-12-slim.tar"
if [ ! -s "$base_tar" ]; then
  clean_conf=$(mktemp)
  # The apt clean-up of the official slim images (/etc/apt/apt.conf.d/docker-clean).
  cat >"$clean_conf" <<'APT'
DPkg::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/archives/partial/*.deb /var/cache/apt/*.bin || true"; };
APT::Update::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb /var/cache/apt/archives/partial/*.deb /var/cache/apt/*.bin || true"; };
Dir::Cache::pkgcache "";
Dir::Cache::srcpkgcache "";
APT
  mmdebstrap --variant=minbase --format=tar --quiet \
    --hook-dir=/usr/share/mmdebstrap/hooks/merged-usr \
    --dpkgopt='path-exclude=/usr/share/man/*' \
    --dpkgopt='path-exclude=/usr/share/doc/*' \
    --dpkgopt='path-include=/usr/share/doc/*/copyright' \
    --dpkgopt='path-exclude=/usr/share/locale/*' \
    --dpkgopt='path-exclude=/usr/share/info/*' \
    --customize-hook="copy-in $clean_conf /etc/apt/apt.conf.d/" \
    --customize-hook='mv "$1/etc/apt/apt.conf.d/'"$(basename "$clean_conf")"'" "$1/etc/apt/apt.conf.d/docker-clean"' \
    --customize-hook='rm -rf "$1"/var/lib/apt/lists/* "$1"/var/cache/apt/*' \
    bookworm "$base_tar.part" \
    "deb http://deb.debian.org/debian bookworm main" \
    "deb http://deb.debian.org/debian bookworm-updates main" \
    "deb http://deb.debian.org/debian-security bookworm-security main" \
    >"$cache/mmdebstrap.log" 2>&1 || { tail -20 "$cache/mmdebstrap.log" >&2; fail "mmdebstrap of bookworm failed"; }
  mv "$base_tar.part" "$base_tar"
  rm -f "$clean_conf"
fi
base_image="localhost/sead-base:$run_id"
"${pm[@]}" import --quiet "$base_tar" "$base_image" >/dev/null
echo "   $(du -m "$base_tar" | cut -f1) MB"

echo "== the build stage's output: the Dockerfile's cargo command, here"
features=$(sed -n 's/.*cargo build --release --locked \(--no-default-features --features [^ ]*\).*/\1/p' Dockerfile)
[ -n "$features" ] || fail "no 'cargo build --release --locked --no-default-features --features …' in the Dockerfile's build stage"
ort=$(scripts/fetch-onnxruntime.sh)
# shellcheck disable=SC2086
cargo build --release --locked --quiet $features
mkdir -p "$ctx/src/target/release" "$ctx/src/.cache/onnxruntime"
cp target/release/sead-planner "$ctx/src/target/release/sead-planner"
strip "$ctx/src/target/release/sead-planner"
cp "$ort" "$ctx/src/.cache/onnxruntime/libonnxruntime.so"
bin="$ctx/src/target/release/sead-planner"

echo "== the image: the Dockerfile's runtime stage as written"
runtime_from=$(grep -n '^FROM .* AS runtime' Dockerfile | cut -d: -f1)
[ -n "$runtime_from" ] || fail "no 'FROM … AS runtime' stage in the Dockerfile"
{
  echo "FROM scratch AS build"
  echo "LABEL sead-container-test=$run_id"
  echo "COPY src /src"
  tail -n +"$runtime_from" Dockerfile | sed "1s|^FROM [^ ]* AS runtime|FROM $base_image AS runtime|"
} >"$ctx/Dockerfile"
# What the runtime stage copies from the build context (not from the build stage).
while read -r src; do
  cp -r "$src" "$ctx/$src"
done < <(tail -n +"$runtime_from" Dockerfile | awk '$1 == "COPY" && $2 !~ /^--from/ {print $2}')
# Where the runtime stage takes the build stage's output from must exist in it.
while read -r from; do
  [ -e "$ctx$from" ] || fail "the runtime stage copies $from from the build stage, which this script does not stage"
done < <(tail -n +"$runtime_from" Dockerfile | awk '$1 == "COPY" && $2 == "--from=build" {print $3}')
t0=$(date +%s.%N)
"${pm[@]}" build --quiet --format docker --network host "${limits[@]}" -t "$image" -f "$ctx/Dockerfile" "$ctx" >/dev/null \
  || fail "podman build of the runtime stage failed"
echo "   built in $(python3 -c "print(f'{$(date +%s.%N) - $t0:.1f}')") s; layers:"
"${pm[@]}" history --format '{{.Size}}\t{{.CreatedBy}}' "$image" | sed 's/^/     /' | cut -c1-140

echo "== the image's own files"
check_file() {
  "${pm[@]}" run --rm --network none --no-healthcheck "${limits[@]}" --entrypoint /bin/sh "$image" -c "test -e '$1'" \
    || fail "$2"
}
check_file /usr/share/fonts/truetype/dejavu/DejaVuSans.ttf "DejaVu Sans is missing: the PNG labels need fonts-dejavu-core in the runtime stage"
for m in models/*.onnx; do
  check_file "/app/$m" "/app/$m is missing: the runtime stage must copy models/ into /app/models"
done

port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
url="http://127.0.0.1:$port"
echo "== a container on 127.0.0.1:$port (another listen address than the default)"
# Scheduled healthchecks need systemd, absent here: they are run by hand below.
# (podman still says it cannot reach systemd; that line is dropped.)
quiet_run() { "${pm[@]}" run -d --health-interval=disable "${limits[@]}" "$@" 2> >(grep -v 'systemd connection' >&2) >/dev/null; }
quiet_run --name "$run_id-main" --network host -e SEAD_ADDR="127.0.0.1:$port" "$image"
t0=$(date +%s.%N)
ready=""
for _ in $(seq 150); do
  if "$bin" healthcheck --url "$url/readyz" 2>/dev/null; then ready=1; break; fi
  sleep 0.1
done
if [ -z "$ready" ]; then
  "${pm[@]}" logs "$run_id-main" 2>&1 | tail -5 >&2
  fail "the container did not become ready on $url (its log is above)"
fi
echo "   ready in $(python3 -c "print(f'{$(date +%s.%N) - $t0:.2f}')") s"

echo "== plans equal to the binary's own, a PNG equal to the golden picture"
export SEAD_ORT_LIB="$ort"
python3 - "$url" "$bin" <<'PY'
import json, subprocess, sys, urllib.request
url, bin_ = sys.argv[1], sys.argv[2]
def post(path, body, accept=None):
    req = urllib.request.Request(url + path, data=json.dumps(body).encode(),
                                 headers={"Content-Type": "application/json", **({"Accept": accept} if accept else {})})
    with urllib.request.urlopen(req, timeout=10) as r:
        return r.status, r.read()
for scenario in ["fighter-jammer", "fighter-decoy"]:
    expected = json.loads(subprocess.run([bin_, "simulate", "--scenario", scenario, "--json"],
                                         check=True, capture_output=True).stdout)
    sit = {"uavs": [{"x_km": 40.0, "y_km": 40.0}, {"x_km": 30.0, "y_km": 30.0}], "sams": [{"x_km": 80.0, "y_km": 80.0}]}
    status, body = post("/plan", {"scenario": scenario, "situation": sit})
    got = json.loads(body)
    if status != 200 or got != expected:
        sys.exit(f"container-test: FAILED: the {scenario} plan differs from `simulate --json` "
                 f"({got.get('outcome')} vs {expected.get('outcome')})")
    print(f"   {scenario}: plan {got['plan_id']} equal, {got['outcome']['status']} in {got['steps']} steps")
    status, png = post("/plan/render", {"scenario": scenario, "situation": sit}, "image/png")
    golden = open(f"docs/pictures/{scenario}-nominal.png", "rb").read()
    if png != golden:
        sys.exit(f"container-test: FAILED: the {scenario} PNG ({len(png)} bytes) differs from "
                 f"docs/pictures/{scenario}-nominal.png ({len(golden)} bytes): fonts (fonts-dejavu-core) or renderer")
    print(f"   {scenario}: PNG equal to the golden picture ({len(png)} bytes)")
PY

echo "== the HEALTHCHECK, with that address and with the default settings"
"${pm[@]}" healthcheck run "$run_id-main" || fail "HEALTHCHECK unhealthy with SEAD_ADDR=127.0.0.1:$port"
echo "   healthy with SEAD_ADDR=127.0.0.1:$port"
quiet_run --name "$run_id-default" --network none "$image"
healthy=""
for _ in $(seq 50); do
  if "${pm[@]}" healthcheck run "$run_id-default" >/dev/null 2>&1; then healthy=1; break; fi
  sleep 0.2
done
[ -n "$healthy" ] || fail "HEALTHCHECK unhealthy with the image's default settings"
echo "   healthy with the defaults"

echo "== the user: not root, cannot write its program or models"
uid=$("${pm[@]}" exec "$run_id-main" id -u)
[ "$uid" != 0 ] || fail "the service runs as root"
for target in /app/sead-planner /app/lib/libonnxruntime.so /app/models /app/models/fighter-jammer.onnx /app; do
  if "${pm[@]}" exec "$run_id-main" /bin/sh -c "touch '$target' || : > '$target/probe'" 2>/dev/null; then
    fail "uid $uid can write $target"
  fi
done
echo "   uid $uid; /app, its binary, library and models are read-only to it"

echo "== SIGTERM during a plan: the plan finishes, the container exits 0 within what the design promises"
# The design: the listener stays open for the drain, then the requests in flight finish,
# each bounded by the request timeout. So the process ends within drain + request
# timeout; how far inside that it ends depends on the machine's load and is reported,
# not asserted.
env_of() { "${pm[@]}" inspect --format '{{range .Config.Env}}{{println .}}{{end}}' "$run_id-main" | sed -n "s/^$1=//p"; }
drain=$(env_of SEAD_DRAIN_S); drain=${drain:-5}
request_timeout=$(env_of SEAD_REQUEST_TIMEOUT_S); request_timeout=${request_timeout:-10}
python3 - "$port" "$run_id-main" "$drain" "$request_timeout" "${pm[*]}" <<'PY'
import json, socket, subprocess, sys, time
port, name, drain, request_timeout, pm = (int(sys.argv[1]), sys.argv[2], float(sys.argv[3]),
                                          float(sys.argv[4]), sys.argv[5].split())
body = json.dumps({"scenario": "fighter-decoy", "situation": {"uavs": [{"x_km": 40, "y_km": 40}, {"x_km": 30, "y_km": 30}],
                   "sams": [{"x_km": 80, "y_km": 80}]}}).encode()
s = socket.create_connection(("127.0.0.1", port), timeout=10)
head = f"POST /plan HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: {len(body)}\r\nConnection: close\r\n\r\n"
# The plan is under way (its request accepted, half its body sent) when SIGTERM comes.
s.sendall(head.encode() + body[:20])
time.sleep(0.3)
t0 = time.time()
subprocess.run(pm + ["kill", "--signal", "TERM", name], check=True, capture_output=True)
time.sleep(1.0)
s.sendall(body[20:])
answer = b""
while chunk := s.recv(65536):
    answer += chunk
status = answer.split(b" ", 2)[1].decode() if answer else "none"
if status != "200":
    sys.exit(f"container-test: FAILED: the plan under way at SIGTERM got {status}")
code = subprocess.run(pm + ["wait", name], check=True, capture_output=True, text=True).stdout.strip()
took = time.time() - t0
bound = drain + request_timeout
print(f"   the plan answered 200; exit code {code} {took:.1f} s after SIGTERM "
      f"(drain {drain:g} s; promised bound drain + request timeout = {bound:g} s)")
if code != "0":
    sys.exit(f"container-test: FAILED: exit code {code} after SIGTERM")
if took < drain:
    sys.exit(f"container-test: FAILED: exit {took:.1f} s after SIGTERM, before the drain of {drain:g} s ended")
if took > bound:
    sys.exit(f"container-test: FAILED: exit {took:.1f} s after SIGTERM, more than drain + request timeout ({bound:g} s)")
PY
echo "== ONNX Runtime writes nothing under the home (its telemetry is off)"
written=$("${pm[@]}" run --rm --network none --no-healthcheck "${limits[@]}" -e HOME=/tmp --entrypoint /bin/sh "$image" \
  -c '/app/sead-planner check-model /app/models/fighter-jammer.onnx >/dev/null && find /tmp -mindepth 1') \
  || fail "check-model failed in the image"
[ -z "$written" ] || fail "ONNX Runtime wrote under the home: $written"
echo "   nothing under HOME=/tmp after loading a model"

echo "== Kubernetes manifests: validated, and the Deployment run with podman kube play"
py=$(scripts/setup-python.sh)
"$(dirname "$py")/kubernetes-validate" --strict --quiet deploy/kubernetes/{deployment,service,hpa,pdb}.yaml \
  || fail "the manifests of deploy/kubernetes/ do not validate"
echo "   deployment, service, hpa, pdb: valid (kubernetes-validate --strict)"
kport=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
hport=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
# The Deployment as written, on this image, one replica, on the host's network (the
# only one podman has here) with loopback addresses on free ports.
"$py" - "$image" "$kport" "$hport" "$kube_yaml" <<'PY'
import sys, yaml
image, port, hport, out = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
d = yaml.safe_load(open("deploy/kubernetes/deployment.yaml"))
d["spec"]["replicas"] = 1
spec = d["spec"]["template"]["spec"]
spec["hostNetwork"] = True
c = spec["containers"][0]
sc = c["securityContext"]
assert sc["readOnlyRootFilesystem"] is True and spec["securityContext"]["runAsNonRoot"] is True, "the manifest must keep its read-only root and non-root user"
c["image"] = image
c["env"] = [e for e in c["env"] if e["name"] != "SEAD_HEALTH_ADDR"] + [
    {"name": "SEAD_ADDR", "value": f"127.0.0.1:{port}"},
    {"name": "SEAD_HEALTH_ADDR", "value": f"127.0.0.1:{hport}"},
]
# Host networking: no port mappings (podman refuses them there).
c.pop("ports", None)
for probe in ("startupProbe", "readinessProbe", "livenessProbe"):
    c.pop(probe, None)  # run by hand below: podman's scheduled probes need systemd
yaml.safe_dump(d, open(out, "w"))
PY
# The pod's containers (its pause container too) take podman's own limits, which must
# not exceed what the session may set without CAP_SYS_RESOURCE.
prlimit --nofile=4096:4096 --nproc=4096:4096 "${pm[@]}" kube play "$kube_yaml" \
  2> >(grep -v 'systemd connection' >&2) >/dev/null \
  || fail "podman kube play of deploy/kubernetes/deployment.yaml failed"
ready=""
for _ in $(seq 600); do
  if "$bin" healthcheck --url "http://127.0.0.1:$hport/readyz" 2>/dev/null; then ready=1; break; fi
  sleep 0.1
done
pod_ctr=$("${pm[@]}" ps --filter "label=app.kubernetes.io/name=sead-planner" --format '{{.Names}}' | grep -v infra | head -1)
if [ -z "$ready" ]; then
  [ -n "$pod_ctr" ] && "${pm[@]}" logs "$pod_ctr" 2>&1 | tail -5 >&2
  fail "the pod of deploy/kubernetes/deployment.yaml did not become ready on its health port"
fi
[ "$("${pm[@]}" inspect --format '{{.HostConfig.ReadonlyRootfs}}' "$pod_ctr")" = "true" ] \
  || fail "the pod's container does not run with a read-only root"
python3 - "$kport" "$hport" <<'PY'
import json, sys, urllib.request
port, hport = sys.argv[1], sys.argv[2]
sit = {"uavs": [{"x_km": 40.0, "y_km": 40.0}, {"x_km": 30.0, "y_km": 30.0}], "sams": [{"x_km": 80.0, "y_km": 80.0}]}
req = urllib.request.Request(f"http://127.0.0.1:{port}/plan", data=json.dumps({"scenario": "fighter-jammer", "situation": sit}).encode(),
                             headers={"Content-Type": "application/json"})
with urllib.request.urlopen(req, timeout=10) as r:
    plan = json.loads(r.read())
if plan["outcome"]["status"] != "success":
    sys.exit(f"container-test: FAILED: the pod's plan is {plan['outcome']}")
with urllib.request.urlopen(f"http://127.0.0.1:{hport}/healthz", timeout=5) as r:
    assert r.status == 200
print(f"   pod ready on its health port {hport} with a read-only root; planned {plan['plan_id']} on {port}")
PY
"${pm[@]}" kube down "$kube_yaml" >/dev/null 2>&1 || fail "podman kube down failed"
: >"$kube_yaml"

echo "== container test ok ($(( $(date +%s) - t_start )) s)"
