"""Open- and closed-loop robustness of 12 seeded wide fighter-jammer starts on two
servers (the build before a change on 39320, after on 39321), sigma 2 km SAM / 0.5 km UAVs.
Usage: open_loop_before_after.py
docs/benchmarks.md, "Ground-station files flown", quotes its output."""
import json, random, urllib.request
random.seed(3)
def post(port, body):
    req=urllib.request.Request(f"http://127.0.0.1:{port}/plan",data=json.dumps(body).encode(),headers={"Content-Type":"application/json"})
    with urllib.request.urlopen(req,timeout=120) as r: return json.loads(r.read())
rows=[]
n=0
while n<12:
    sam=[random.uniform(60,90),random.uniform(60,90)]
    uavs=[[random.uniform(5,35),random.uniform(5,35)] for _ in range(2)]
    if any(((u[0]-sam[0])**2+(u[1]-sam[1])**2)**0.5<50 for u in uavs): continue
    body={"scenario":"fighter-jammer","situation":{"uavs":[{"x_km":u[0],"y_km":u[1]} for u in uavs],"sams":[{"x_km":sam[0],"y_km":sam[1]}]},
          "uncertainty":{"sam_pos_std_km":2.0,"uav_pos_std_km":0.5,"samples":256,"seed":1}}
    old=post(39320,body); new=post(39321,body)
    if old["outcome"]["status"]!="success": continue
    n+=1
    rows.append((old["robustness"]["open_loop"]["success_probability"], new["robustness"]["open_loop"]["success_probability"], new["robustness"]["closed_loop"]["success_probability"]))
for r in rows: print("open-loop before %.3f after %.3f (closed-loop %.3f)"%r)
print("before", min(r[0] for r in rows), max(r[0] for r in rows), "after", min(r[1] for r in rows), max(r[1] for r in rows))
