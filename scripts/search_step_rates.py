"""Step rate of maximal searches (best, 1024 x 32) from 3 random starts of each scenario,
one at a time: the simulator steps each ran (sead_steps_simulated_total before and
after, from the health listener on 39301) over its wall time.
Usage: search_step_rates.py [SEED]   (server on 127.0.0.1:39300, --health-addr 127.0.0.1:39301)
docs/benchmarks.md, "Same plan under any load", quotes its output."""
import json, time, urllib.request, random, sys
def metric(name):
    t=urllib.request.urlopen("http://127.0.0.1:39301/metrics").read().decode()
    for l in t.splitlines():
        if l.startswith(name+" ") : return float(l.split()[1])
def post(body):
    req=urllib.request.Request("http://127.0.0.1:39300/plan",data=json.dumps(body).encode(),headers={"Content-Type":"application/json"})
    try:
        with urllib.request.urlopen(req,timeout=60) as r: return r.status, json.loads(r.read())
    except urllib.error.HTTPError as e: return e.code, json.loads(e.read())
random.seed(int(sys.argv[1]) if len(sys.argv)>1 else 1)
for sc in ["fighter-jammer","fighter-decoy","fighter-jammer-fixed-wing","fighter-decoy-fixed-wing"]:
  for i in range(3):
    sit={"uavs":[{"x_km":random.uniform(5,50),"y_km":random.uniform(5,50)},{"x_km":random.uniform(5,50),"y_km":random.uniform(5,50)}],"sams":[{"x_km":random.uniform(60,95),"y_km":random.uniform(60,95)}]}
    body={"scenario":sc,"situation":sit,"search":{"mode":"best","candidates":1024,"iterations":32,"seed":i}}
    a=metric("sead_steps_simulated_total"); t=time.time(); st,d=post(body); dt=time.time()-t; b=metric("sead_steps_simulated_total")
    s=d.get("search") or {}
    print(sc, st, d.get("outcome",{}).get("status"), "det", s.get("deterministic_outcome",{}).get("status"), "cands", s.get("candidates"), "cut", s.get("cut_short"), f"steps {b-a:.0f} {dt:.2f}s rate {(b-a)/dt/1e6:.2f}M/s", d.get("detail","")[:100])
