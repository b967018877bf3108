"""Reads a plan's GeoJSON with shapely, as GIS tools do, and checks it against the
plan's JSON answer (tests/it/package.rs runs it).

Usage: check_geojson.py PLAN.geojson PLAN.json
- every feature's geometry loads (shapely.geometry.shape) and is valid;
- one LineString track per UAV, its first point the UAV's start as the answer gives
  it in degrees;
- one Point per SAM, and each SAM's range ring a closed ring about it (every vertex
  within 1 % of the ring's radius of the point, by the great-circle distance);
- each milestone event a Point.
Prints "ok" and exits 0, or prints what differs and exits 1.
"""
import json
import math
import sys

from shapely.geometry import shape
from shapely.validation import explain_validity

geo = json.load(open(sys.argv[1]))
plan = json.load(open(sys.argv[2]))
bad = []


def metres(a, b):
    """Haversine distance between (lon, lat) pairs, m."""
    r = 6371008.8
    (lo1, la1), (lo2, la2) = [(math.radians(p[0]), math.radians(p[1])) for p in (a, b)]
    h = math.sin((la2 - la1) / 2) ** 2 + math.cos(la1) * math.cos(la2) * math.sin((lo2 - lo1) / 2) ** 2
    return 2 * r * math.asin(math.sqrt(h))


if geo.get("type") != "FeatureCollection":
    bad.append(f"type {geo.get('type')}")
tracks, sams, rings, events = {}, {}, {}, 0
for f in geo["features"]:
    g = shape(f["geometry"])
    if not g.is_valid:
        bad.append(f"invalid {g.geom_type}: {explain_validity(g)} ({f['properties']})")
    p = f["properties"]
    kind = p.get("feature")
    if kind == "track":
        tracks[p["uav"]] = g
    elif kind == "sam":
        sams[p["sam"]] = g
    elif kind == "ring" and p.get("ring") == "sam_range":
        rings[p["sam"]] = (g, p["radius_km"])
    elif kind == "event":
        events += 1
        if g.geom_type != "Point":
            bad.append(f"event geometry {g.geom_type}")
n_uavs = len(plan["package"]["uavs"]) if plan.get("package") else len(plan["trajectory"])
n_sams = len(plan["package"]["sams"]) if plan.get("package") else 1
if sorted(tracks) != list(range(n_uavs)):
    bad.append(f"tracks for uavs {sorted(tracks)}, expected 0..{n_uavs}")
for track in plan["trajectory"]:
    g = tracks.get(track["uav"])
    if g is None:
        continue
    if g.geom_type not in ("LineString", "MultiLineString"):
        bad.append(f"track {track['uav']} is a {g.geom_type}")
        continue
    first = g.coords[0] if g.geom_type == "LineString" else g.geoms[0].coords[0]
    p0 = track["points"][0]
    if metres(first, (p0["lon_deg"], p0["lat_deg"])) > 1.0:
        bad.append(f"track {track['uav']} starts at {first}, the answer at {p0}")
if sorted(sams) != list(range(n_sams)):
    bad.append(f"SAM points {sorted(sams)}, expected 0..{n_sams}")
for j, (ring, radius_km) in rings.items():
    centre = sams.get(j)
    coords = list(ring.exterior.coords) if ring.geom_type == "Polygon" else list(ring.coords)
    if coords[0] != coords[-1]:
        bad.append(f"SAM {j}'s ring is not closed")
    if centre is not None:
        worst = max(abs(metres(c, (centre.x, centre.y)) - radius_km * 1000) for c in coords)
        if worst > 0.01 * radius_km * 1000:
            bad.append(f"SAM {j}'s ring strays {worst:.0f} m from its {radius_km} km radius")
if len(rings) != n_sams:
    bad.append(f"{len(rings)} SAM range rings, expected {n_sams}")
if events == 0:
    bad.append("no event")
print("\n".join(bad) if bad else "ok")
sys.exit(1 if bad else 0)
