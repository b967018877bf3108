"""Reads the ground-station files the service wrote with the libraries ground stations
use, and checks them against the plan (tests/it/ground.rs runs it).

Usage: check_ground_files.py EXPECTED.json
EXPECTED: one expectation, or a list of them (one process reads them all):
          {"wpl": path, "qgc": path, "home": [lat, lon],
           "items": [{"command": c, "frame": f, "lat": .., "lon": .., "alt": .., "params": [p1..p4]}],
           "fence": {"circles": [{"circle": {"center": [lat, lon], "radius": m}, "inclusion": false}],
                     "polygon": [[lat, lon], ...]}}
- the WPL file through pymavlink's waypoint loader (mavwp.MAVWPLoader);
- the .plan file through MAVSDK's QGroundControl import (PyPI `mavsdk`, MissionRaw):
  its mission items, and its geofence as the fence items MAVSDK would upload (an
  exclusion circle per SAM, the map's square as inclusion polygon vertices); in-process: MAVSDK needs a vehicle to exist before a plugin can be made, so one
  PX4 heartbeat is fed to it over a raw connection (no network, no vehicle).
Prints "ok" and exits 0, or prints what differs and exits 1.
"""
import json
import math
import sys

from pymavlink import mavwp

exps = json.load(open(sys.argv[1]))
exps = exps if isinstance(exps, list) else [exps]
bad = []


def close(a, b, tol):
    return abs(a - b) <= tol


def check_wpl(exp):
    loader = mavwp.MAVWPLoader()
    n = loader.load(exp["wpl"])
    if n != len(exp["items"]) + 1:
        bad.append(f"wpl: {n} items, expected {len(exp['items']) + 1} (home + items)")
    home = loader.wp(0)
    if home.command != 16 or home.frame != 0 or home.current != 1:
        bad.append(f"wpl home: command {home.command} frame {home.frame} current {home.current}")
    if not (close(home.x, exp["home"][0], 1e-6) and close(home.y, exp["home"][1], 1e-6)):
        bad.append(f"wpl home at {home.x}, {home.y}, expected {exp['home']}")
    for i, e in enumerate(exp["items"], start=1):
        if i >= n:
            break
        w = loader.wp(i)
        if w.seq != i or w.command != e["command"] or w.frame != e["frame"]:
            bad.append(f"wpl item {i}: seq {w.seq} command {w.command} frame {w.frame}, expected {e}")
        if "lat" in e and not (
            close(w.x, e["lat"], 1e-6) and close(w.y, e["lon"], 1e-6) and close(w.z, e["alt"], 1e-6)
        ):
            bad.append(f"wpl item {i} at {w.x}, {w.y}, {w.z}, expected {e}")
        got = [w.param1, w.param2, w.param3, w.param4]
        # An unset param is NaN in the text form too (one convention: yaw unchanged).
        if any(not math.isnan(g) if p is None else not close(g, p, 1e-6) for g, p in zip(got, e["params"])):
            bad.append(f"wpl item {i} params {got}, expected {e['params']}")
        if w.autocontinue != 1:
            bad.append(f"wpl item {i} does not continue")


# --- .plan through MAVSDK's QGroundControl import
from mavsdk import ComponentType, Configuration, Mavsdk, log_subscribe  # noqa: E402
from mavsdk.plugins.mission_raw.mission_raw import MissionRaw  # noqa: E402
from pymavlink.dialects.v20 import common as mav  # noqa: E402

log_subscribe(lambda *args: True)
sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
sdk.add_any_connection("raw://")
sdk.subscribe_raw_bytes_to_be_sent(lambda b: None)
hb = mav.MAVLink_heartbeat_message(
    mav.MAV_TYPE_FIXED_WING, mav.MAV_AUTOPILOT_PX4, 0, 0, mav.MAV_STATE_STANDBY, 3
)
sdk.pass_received_raw_bytes(hb.pack(mav.MAVLink(None, srcSystem=1, srcComponent=1)))
system = sdk.first_autopilot(5.0)
if system is None:
    bad.append("mavsdk: no system after the heartbeat")


def check_qgc(exp):
    data = MissionRaw(system).import_qgroundcontrol_mission(exp["qgc"])
    items = data.mission_items
    if len(items) != len(exp["items"]):
        bad.append(f"qgc: {len(items)} items, expected {len(exp['items'])}")
    for k, (it, e) in enumerate(zip(items, exp["items"])):
        if it.seq != k or it.command != e["command"] or it.frame != e["frame"]:
            bad.append(f"qgc item {k}: seq {it.seq} command {it.command} frame {it.frame}, expected {e}")
        if "lat" in e:
            # MAVSDK gives positions as int32 degrees × 1e7.
            if not (
                abs(it.x - round(e["lat"] * 1e7)) <= 1
                and abs(it.y - round(e["lon"] * 1e7)) <= 1
                and close(it.z, e["alt"], 1e-3)
            ):
                bad.append(f"qgc item {k} at {it.x}, {it.y}, {it.z}, expected {e}")
        got = [it.param1, it.param2, it.param3, it.param4]
        for g_, p in zip(got, e["params"]):
            if p is None:
                if not math.isnan(g_):
                    bad.append(f"qgc item {k}: unset param read as {g_}")
            elif not close(g_, p, 1e-4):
                bad.append(f"qgc item {k} params {got}, expected {e['params']}")
    if len(data.rally_items):
        bad.append("qgc: rally items where none were written")
    # MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION (5001), _CIRCLE_EXCLUSION (5004).
    fence = exp["fence"]
    got_circles = sorted((f.x, f.y, f.param1) for f in data.geofence_items if f.command == 5004)
    want_circles = sorted((round(c["circle"]["center"][0] * 1e7), round(c["circle"]["center"][1] * 1e7),
                           c["circle"]["radius"]) for c in fence["circles"])
    if len(got_circles) != len(want_circles) or any(
        abs(g[0] - w[0]) > 1 or abs(g[1] - w[1]) > 1 or not close(g[2], w[2], 1e-3)
        for g, w in zip(got_circles, want_circles)
    ):
        bad.append(f"qgc fence circles {got_circles}, expected {want_circles}")
    vertices = [f for f in data.geofence_items if f.command == 5001]
    want = fence["polygon"]
    if len(vertices) != len(want) or any(int(v.param1) != len(want) for v in vertices) or any(
        abs(v.x - round(p[0] * 1e7)) > 1 or abs(v.y - round(p[1] * 1e7)) > 1 for v, p in zip(vertices, want)
    ):
        bad.append(f"qgc fence polygon {[(v.x, v.y, v.param1) for v in vertices]}, expected {want}")
    other = [f.command for f in data.geofence_items if f.command not in (5001, 5004)]
    if other:
        bad.append(f"qgc: unexpected fence items {other}")


for exp in exps:
    before = len(bad)
    check_wpl(exp)
    if system is not None:
        check_qgc(exp)
    # Which files each problem is about, when there are several.
    bad[before:] = [f"{exp['qgc']}: {b}" for b in bad[before:]]
sdk.destroy()

if bad:
    print("\n".join(bad))
    sys.exit(1)
print(f"ok: {len(exps)} plan and WPL pairs")
