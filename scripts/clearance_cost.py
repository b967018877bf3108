"""What a safety buffer costs: plans the same random starts of both -fixed-wing
scenarios without and with `clearance_km`, and counts successes, searches and the mean
mission time of the starts both plan. The starts are drawn as tests/it/flyable.rs
draws them, from another seed (nothing was chosen on these).
Usage: clearance_cost.py [N] [CLEARANCE_KM]   (server on 127.0.0.1:39300)
README's "A safety buffer" quotes its output."""
import json, math, random, sys, urllib.request

N = int(sys.argv[1]) if len(sys.argv) > 1 else 200
C = float(sys.argv[2]) if len(sys.argv) > 2 else 1.2


def post(body):
    req = urllib.request.Request("http://127.0.0.1:39300/plan", data=json.dumps(body).encode(),
                                 headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=120) as r:
        return json.loads(r.read())


rng = random.Random(20261221)
for name in ["fighter-jammer-fixed-wing", "fighter-decoy-fixed-wing"]:
    rows = []
    while len(rows) < N:
        sam = [rng.uniform(60, 90), rng.uniform(60, 90)]
        uavs = [[rng.uniform(5, 35), rng.uniform(5, 35)] for _ in range(2)]
        if any(math.dist(u, sam) < 40 + 10 for u in uavs):
            continue
        base = {"scenario": name, "omit": ["trajectory", "decisions", "events", "waypoints"],
                "situation": {"uavs": [{"x_km": x, "y_km": y} for x, y in uavs],
                              "sams": [{"x_km": sam[0], "y_km": sam[1]}]}}
        plain = post(base)
        kept = post(dict(base, clearance_km=C))
        rows.append((plain, kept))
    ok = lambda p: p["outcome"]["status"] == "success"
    both = [(a, b) for a, b in rows if ok(a) and ok(b)]
    mean = lambda xs: sum(xs) / max(len(xs), 1)
    ta = mean([a["mission_time_s"] for a, _ in both])
    tb = mean([b["mission_time_s"] for _, b in both])
    print(f"{name}: {N} starts; success without {sum(ok(a) for a, _ in rows)}, with {C} km "
          f"{sum(ok(b) for _, b in rows)}; searched without {sum(a['search']['searched'] for a, _ in rows)}, "
          f"with {sum(b['search']['searched'] for _, b in rows)}; mean mission time of the {len(both)} "
          f"both plan: {ta:.1f} s without, {tb:.1f} s with (+{100 * (tb / ta - 1):.1f} %); "
          f"longer with {sum(b['mission_time_s'] > a['mission_time_s'] for a, b in both)}")
