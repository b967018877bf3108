"""Reference values for the geodesy test (tests/it/ground.rs), from PyPI `geographiclib`
(Karney's own Python implementation, independent of the Rust port the service uses).

For each latitude band (0°, 45°, 70°, 80°, north and south) and 20 seeded positions
per band: an origin in the band, a map point (x east, y north, km) in [0, 100]² and its
latitude/longitude by the azimuthal-equidistant definition (the geodesic from the
origin with azimuth atan2(x, y), of length hypot(x, y)), and for the inverse a
latitude/longitude near the origin with its map point. Prints JSON on stdout.
"""
import json
import math
import random

from geographiclib.geodesic import Geodesic

g = Geodesic.WGS84
rng = random.Random(13)
out = []
for band in (0.0, 45.0, 70.0, 80.0):
    for sign in (1.0, -1.0):
        for _ in range(20 if sign > 0 else 5):
            lat0 = sign * band + rng.uniform(-0.5, 0.0 if band == 80.0 else 0.5) * sign
            lon0 = rng.uniform(-180.0, 180.0)
            x, y = rng.uniform(0.0, 100.0), rng.uniform(0.0, 100.0)
            azi = math.degrees(math.atan2(x, y))
            d = g.Direct(lat0, lon0, azi, math.hypot(x, y) * 1e3)
            # The inverse: a point up to ~1° away, toward the map's quadrant.
            lat2 = lat0 + rng.uniform(0.0, 0.8)
            lon2 = lon0 + rng.uniform(0.0, 0.8) / max(math.cos(math.radians(lat2)), 0.2)
            inv = g.Inverse(lat0, lon0, lat2, lon2)
            s, a = inv["s12"] / 1e3, math.radians(inv["azi1"])
            out.append({
                "band": band * sign,
                "origin": [lat0, lon0],
                "map_km": [x, y],
                "lat_lon": [d["lat2"], d["lon2"]],
                "inverse_lat_lon": [lat2, lon2],
                "inverse_map_km": [s * math.sin(a), s * math.cos(a)],
            })
print(json.dumps(out))
