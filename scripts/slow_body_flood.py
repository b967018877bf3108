"""Opens N connections that send a whole request head with Content-Length: 60000, then
a byte a second, and probes /healthz once a second (2 s timeout) for 15 s.
Usage: slow_body_flood.py N [PORT]   (default port 39300)
docs/benchmarks.md, "Same plan under any load", quotes its output."""
import socket, time, sys, threading, http.client
N=int(sys.argv[1]); port=int(sys.argv[2]) if len(sys.argv)>2 else 39300
hogs=[]
def opener():
    for _ in range(N):
        try:
            s=socket.create_connection(("127.0.0.1",port),timeout=5)
            s.sendall(b"POST /plan HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: 60000\r\n\r\n{")
            hogs.append(s)
        except OSError as e: pass
threading.Thread(target=opener,daemon=True).start()
times=[]; fails=0; statuses={}
t_end=time.time()+15
while time.time()<t_end:
    t=time.time()
    try:
        c=http.client.HTTPConnection("127.0.0.1",port,timeout=2); c.request("GET","/healthz"); r=c.getresponse(); r.read(); statuses[r.status]=statuses.get(r.status,0)+1; c.close()
        times.append(time.time()-t)
    except Exception as e: fails+=1; print("fail at", round(t-t_end+15,2), repr(e))
    for i,s in enumerate(list(hogs)):
        try: s.send(b" ")
        except OSError:
            try:
                n=socket.create_connection(("127.0.0.1",port),timeout=5)
                n.sendall(b"POST /plan HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: 60000\r\n\r\n{")
                hogs[i]=n
            except OSError: pass
    time.sleep(max(0,1-(time.time()-t)))
times.sort()
print(f"hogs {len(hogs)} probes {len(times)} fails {fails} statuses {statuses} max {times[-1]*1000 if times else -1:.0f} ms p50 {times[len(times)//2]*1000 if times else -1:.0f} ms")
