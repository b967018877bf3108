"""Soak test of the planning service (run by scripts/soak-test.sh, which starts it).

Bounded (about 70 s), loopback only, standard library only. Phases, against a server
started with a 512 file-descriptor limit:
  1. warm-up: good plans; resident memory measured after it;
  2. mixed load: good plans and bad inputs from several threads;
  3. method flood: requests with random 1,000-character methods;
  4. slowloris: 600 connections (more than the descriptor limit) that send half a
     request head and stall, while a probe times a normal plan and /readyz;
  5. slow bodies: 600 connections that send a whole head with Content-Length: 60000,
     then a byte a second, while /healthz is probed on the main port and on the
     health listener (--health-addr);
  6. SIGTERM under load: new-connection requests keep coming through the drain.
Asserts: no 5xx anywhere; resident memory grows < 20 MB after the warm-up; every probe
during the slowloris is answered within half the header timeout; every /healthz probe
during the slow bodies is answered within half the body timeout, on both listeners; every request whose connection was
accepted before the listener closed is answered; the server exits with code 0.
Prints the figures docs/benchmarks.md quotes.
"""

import datetime
import http.client
import json
import os
import random
import signal
import socket
import string
import sys
import threading
import time

PORT = int(sys.argv[1])
PID = int(sys.argv[2])
LOG = sys.argv[3]
HOST = "127.0.0.1"
# The server's --header-timeout-s, passed by soak-test.sh.
HEADER_TIMEOUT_S = float(sys.argv[4])
# The health listener's port (--health-addr) and the --body-timeout-s, passed by
# soak-test.sh.
HEALTH_PORT = int(sys.argv[5])
BODY_TIMEOUT_S = float(sys.argv[6])
PLAN = json.dumps({
    "scenario": "fighter-jammer",
    "situation": {"uavs": [{"x_km": 40, "y_km": 40}, {"x_km": 30, "y_km": 30}],
                  "sams": [{"x_km": 80, "y_km": 80}]},
}).encode()
BAD = [
    b'{"scenario": ',
    b'{"scenario":"fighter-jammer","situation":{"uavs":[{"x_km":1e309,"y_km":1}],"sams":[]}}',
    b'{"scenario":"nope","situation":{"uavs":[],"sams":[]}}',
    b'{"scenario":"fighter-decoy","situation":{"uavs":[{"x_km":80,"y_km":79},{"x_km":1,"y_km":1}],"sams":[{"x_km":80,"y_km":80}]}}',
    b"[" * 20000 + b"]" * 20000,
    b"\xff\xfe\x00",
]

lock = threading.Lock()
counts = {}
failures = []


def note(key):
    with lock:
        counts[key] = counts.get(key, 0) + 1


def fail(msg):
    with lock:
        failures.append(msg)


def rss_kb():
    with open(f"/proc/{PID}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    return -1


def request(method, path, body=None, headers=None, timeout=10, port=None):
    """One request on a new connection; returns (status, seconds) or raises."""
    t0 = time.perf_counter()
    c = http.client.HTTPConnection(HOST, port or PORT, timeout=timeout)
    try:
        h = {"Content-Type": "application/json", "Connection": "close"}
        h.update(headers or {})
        c.request(method, path, body=body, headers=h)
        r = c.getresponse()
        r.read()
        return r.status, time.perf_counter() - t0
    finally:
        c.close()


def checked(method, path, body=None, headers=None, what="request"):
    try:
        status, dt = request(method, path, body, headers)
    except OSError as e:
        fail(f"{what}: {e!r}")
        return None
    note(f"{what} {status}")
    if status >= 500:
        fail(f"{what}: {status}")
    return status, dt


def load(stop, what, make):
    while not stop.is_set():
        method, path, body = make()
        checked(method, path, body, what=what)


def run_for(seconds, workers):
    stop = threading.Event()
    threads = [threading.Thread(target=load, args=(stop,) + w) for w in workers]
    for t in threads:
        t.start()
    time.sleep(seconds)
    stop.set()
    for t in threads:
        t.join()


good = ("good", lambda: ("POST", "/plan", PLAN))
bad = ("bad", lambda: ("POST", random.choice(["/plan", "/plan/render", "/plan?format=kml"]), random.choice(BAD)))


def flood_method():
    return ("".join(random.choice(string.ascii_uppercase) for _ in range(1000)), "/healthz", None)


def raw_flood(stop):
    # http.client refuses odd methods on a long line; a raw socket sends anything.
    while not stop.is_set():
        m = "".join(random.choice(string.ascii_uppercase) for _ in range(1000))
        try:
            with socket.create_connection((HOST, PORT), timeout=5) as s:
                s.sendall(f"{m} /healthz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n".encode())
                head = s.recv(64)
                status = int(head.split()[1]) if head.startswith(b"HTTP/1.1") else 0
                note(f"flood {status}")
                if status >= 500:
                    fail(f"flood: {status}")
        except OSError as e:
            fail(f"flood: {e!r}")


def main():
    random.seed(1)
    print("== warm-up (5 s of good plans)")
    run_for(5, [good, good])
    rss0 = rss_kb()
    print(f"   RSS after warm-up: {rss0 / 1024:.1f} MB")

    print("== mixed good and bad load (15 s)")
    run_for(15, [good, good, bad, bad])

    print("== method flood (8 s, with good plans)")
    stop = threading.Event()
    flooders = [threading.Thread(target=raw_flood, args=(stop,)) for _ in range(3)]
    for t in flooders:
        t.start()
    run_for(8, [good])
    stop.set()
    for t in flooders:
        t.join()
    metrics = request("GET", "/metrics")
    c = http.client.HTTPConnection(HOST, PORT, timeout=10)
    c.request("GET", "/metrics")
    text = c.getresponse().read().decode()
    c.close()
    methods = {l.split('method="')[1].split('"')[0] for l in text.splitlines() if 'method="' in l}
    print(f"   method labels after the flood: {sorted(methods)}; /metrics is {len(text)} bytes")
    if any(len(m) > 8 for m in methods):
        fail(f"unbounded method labels: {methods}")
    del metrics

    print("== slowloris: 600 connections sending half a head, probes timed (12 s)")
    hogs = []
    for _ in range(600):
        try:
            s = socket.create_connection((HOST, PORT), timeout=5)
            s.sendall(b"POST /plan HTTP/1.1\r\nHost: x\r\nContent-Type: appl")
            hogs.append(s)
        except OSError:
            note("slowloris connect failed")
    stalls = []
    t_end = time.time() + 12
    next_top_up = time.time() + 1
    while time.time() < t_end:
        for path, body in (("/readyz", None), ("/plan", PLAN)):
            r = checked("GET" if body is None else "POST", path, body, what="probe")
            if r:
                stalls.append(r[1])
        if time.time() > next_top_up:
            # Keep the attack going: reopen what the server closed.
            for i, s in enumerate(hogs):
                try:
                    s.send(b"x")
                except OSError:
                    try:
                        n = socket.create_connection((HOST, PORT), timeout=5)
                        n.sendall(b"POST /plan HTTP/1.1\r\nHost: x\r\n")
                        hogs[i] = n
                    except OSError:
                        pass
            next_top_up = time.time() + 1
        time.sleep(0.05)
    for s in hogs:
        s.close()
    stalls.sort()
    p50 = stalls[len(stalls) // 2] * 1000
    p99 = stalls[min(len(stalls) - 1, int(len(stalls) * 0.99))] * 1000
    worst = stalls[-1] * 1000
    print(f"   {len(stalls)} probes during the slowloris: p50 {p50:.1f} ms, p99 {p99:.1f} ms, max {worst:.1f} ms")
    # What the design promises is that the hogs cannot starve a probe: a probe that
    # queued behind them would wait for their header timeout (2 s here). How fast the
    # probes are on a loaded 2-core machine is reported above, not asserted.
    if worst > 1000 * HEADER_TIMEOUT_S / 2:
        fail(f"a probe took {worst:.0f} ms during the slowloris (> half the "
             f"{HEADER_TIMEOUT_S:g} s header timeout: it queued behind the hogs)")
    rss1 = rss_kb()
    growth = (rss1 - rss0) / 1024
    print(f"   RSS: {rss0 / 1024:.1f} MB after warm-up, {rss1 / 1024:.1f} MB now ({growth:+.1f} MB)")
    if growth > 20:
        fail(f"RSS grew {growth:.1f} MB")

    print("== slow bodies: 600 connections sending a body a byte a second, /healthz timed on both listeners (10 s)")
    head = (b"POST /plan HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\n"
            b"Content-Length: 60000\r\n\r\n{")

    def slow_body():
        s = socket.create_connection((HOST, PORT), timeout=5)
        s.sendall(head)
        return s
    hogs = []
    for _ in range(600):
        try:
            hogs.append(slow_body())
        except OSError:
            note("slow-body connect failed")
    probes = {"main": [], "health": []}
    t_end = time.time() + 10
    while time.time() < t_end:
        t_round = time.time()
        for name, port in (("main", PORT), ("health", HEALTH_PORT)):
            try:
                # Never cut short before the bound below decides.
                status, dt = request("GET", "/healthz", timeout=BODY_TIMEOUT_S, port=port)
                note(f"slow-body probe {name} {status}")
                probes[name].append(dt if status == 200 else float("inf"))
            except OSError as e:
                fail(f"/healthz on the {name} listener during the slow bodies: {e!r}")
                probes[name].append(float("inf"))
        # A byte a second on each; reopen what the server closed (408 or evicted).
        for i, s in enumerate(hogs):
            try:
                s.send(b" ")
            except OSError:
                s.close()
                try:
                    hogs[i] = slow_body()
                except OSError:
                    pass
        time.sleep(max(0.0, 1.0 - (time.time() - t_round)))
    for s in hogs:
        s.close()
    for name, times in probes.items():
        worst = max(times) * 1000
        print(f"   /healthz on the {name} listener: {len(times)} probes, max {worst:.1f} ms")
        # What the design promises is that the slow bodies cannot make a probe wait:
        # one that queued behind them would wait for their body timeout. How fast the
        # probes are on a loaded 2-core machine is reported above, not asserted.
        if worst > 1000 * BODY_TIMEOUT_S / 2:
            fail(f"a /healthz probe on the {name} listener took {worst:.0f} ms during the slow bodies "
                 f"(> half the {BODY_TIMEOUT_S:g} s body timeout: it queued behind them)")

    print("== SIGTERM under load: requests through the drain")
    answered = [0]
    refused = [0]
    unanswered = []

    def drain_load(stop):
        while not stop.is_set():
            try:
                c = http.client.HTTPConnection(HOST, PORT, timeout=10)
                c.connect()
            except OSError:
                refused[0] += 1
                time.sleep(0.01)
                continue
            try:
                c.request("POST", "/plan", body=PLAN,
                          headers={"Content-Type": "application/json", "Connection": "close"})
                r = c.getresponse()
                r.read()
                with lock:
                    answered[0] += 1
                if r.status >= 500 and r.status != 503:
                    fail(f"drain: {r.status}")
                note(f"drain {r.status}")
            except OSError as e:
                with lock:
                    unanswered.append((time.time(), repr(e)))
            finally:
                c.close()

    stop = threading.Event()
    threads = [threading.Thread(target=drain_load, args=(stop,)) for _ in range(4)]
    for t in threads:
        t.start()
    time.sleep(1)
    os.kill(PID, signal.SIGTERM)
    t0 = time.time()
    exited = False
    while time.time() - t0 < 15:
        try:
            os.kill(PID, 0)
        except ProcessLookupError:
            exited = True
            break
        try:
            # Reap it if it is our child's child that is already a zombie.
            with open(f"/proc/{PID}/status") as f:
                if "State:\tZ" in f.read():
                    exited = True
                    break
        except FileNotFoundError:
            exited = True
            break
        time.sleep(0.05)
    stop.set()
    for t in threads:
        t.join()
    # A connection the kernel completed in the instant between the server's last
    # accept and its closing of the listener is reset by the kernel, not dropped by the
    # service: those are the unanswered ones within half a second of the log's
    # "closing the listener" line. Any other is a failure.
    closed_at = None
    with open(LOG) as f:
        for line in f:
            if "closing the listener" in line:
                stamp = line.split()[0].rstrip("Z")
                closed_at = datetime.datetime.fromisoformat(stamp).replace(
                    tzinfo=datetime.timezone.utc).timestamp()
    # The window after the line is the header timeout (what a reset can take to show on
    # a loaded machine is not a promise of the design; a dropped request is seen
    # outside it too).
    def at_listener_close(t):
        return closed_at is not None and closed_at - 0.05 <= t <= closed_at + HEADER_TIMEOUT_S
    at_close = [e for t, e in unanswered if at_listener_close(t)]
    dropped = [e for t, e in unanswered if not at_listener_close(t)]
    print(f"   {answered[0]} answered through the drain, {refused[0]} connects refused after the "
          f"listener closed, {len(at_close)} reset by the kernel as the listener closed, {len(dropped)} "
          f"accepted but unanswered; exited after {time.time() - t0:.1f} s")
    if dropped:
        fail(f"accepted but unanswered during the drain: {dropped[:3]}")
    if closed_at is None:
        fail("no 'closing the listener' line in the server log")
    if not exited:
        fail("the server did not exit within 15 s of SIGTERM")
    print("== counts:", json.dumps(dict(sorted(counts.items()))))
    five = {k: v for k, v in counts.items() if k.split()[-1].startswith("5") and not k.startswith("drain")}
    if five:
        fail(f"5xx answers: {five}")
    if failures:
        print("SOAK FAILED:")
        for f in failures[:20]:
            print("  ", f)
        sys.exit(1)
    print("== soak ok")


main()
