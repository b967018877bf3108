"""Posts one plan request from C concurrent threads and counts the distinct answers
(search.compute_ms removed): the same request must give one body at every C.
Usage: same_plan_under_load.py REQUEST.json C [C ...]   (server on 127.0.0.1:39300)
docs/benchmarks.md, "Same plan under any load", quotes its output."""
import json, sys, hashlib, urllib.request, concurrent.futures as cf, time
body=open(sys.argv[1]).read().encode()
def post(_):
    req=urllib.request.Request("http://127.0.0.1:39300/plan",data=body,headers={"Content-Type":"application/json"})
    t=time.time()
    try:
        with urllib.request.urlopen(req,timeout=60) as r: d=json.loads(r.read()); st=r.status
    except urllib.error.HTTPError as e: d=json.loads(e.read()); st=e.code
    if "search" in d: d["search"].pop("compute_ms",None)
    return st, hashlib.sha256(json.dumps(d,sort_keys=True).encode()).hexdigest()[:12], d.get("search",{}).get("cut_short"), round(time.time()-t,1)
for c in [int(x) for x in sys.argv[2:]]:
    with cf.ThreadPoolExecutor(c) as ex: rs=list(ex.map(post, range(c)))
    from collections import Counter
    print("c =",c, Counter((r[0],r[1],r[2]) for r in rs), "times", sorted(r[3] for r in rs))
