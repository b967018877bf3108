//! The map on the Earth. The simulator's map is flat km; a geographic origin (the
//! latitude/longitude of the map's (0, 0) corner, WGS 84) places it on the Earth by the
//! azimuthal-equidistant projection centred on that corner, on the WGS 84 ellipsoid
//! (Karney's geodesics, `geographiclib-rs`): a map point at distance s and bearing θ
//! from (0, 0) (x east, y north: x = s·sin θ, y = s·cos θ) is the point the geodesic
//! from the origin with azimuth θ reaches after s. Both directions are exact to the
//! geodesic solver's nanometres. Distances from the corner are true; across the
//! bearing the scale grows to about 1 + 10⁻⁴ at the far corner (141 km).
//! Pure: no I/O. The GeoJSON form of a plan is built from it in
//! [`crate::api::geojson`], the ground-station files in [`crate::api::ground`].

use geographiclib_rs::{DirectGeodesic, Geodesic, InverseGeodesic};

use crate::fields::FieldErrors;

/// The ellipsoid, built once (its constructor computes series coefficients).
fn wgs84() -> &'static Geodesic {
    static G: std::sync::OnceLock<Geodesic> = std::sync::OnceLock::new();
    G.get_or_init(Geodesic::wgs84)
}

/// Latitude/longitude of the map's (0, 0) corner, degrees (WGS 84).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GeoOrigin {
    lat_deg: f64,
    lon_deg: f64,
}

impl GeoOrigin {
    /// Largest |latitude| accepted for an origin: beyond it the map's corner nears the
    /// pole, where a 100 km map's north and a compass's diverge by tens of degrees.
    pub const MAX_ABS_LAT_DEG: f64 = 80.0;

    /// Checks an origin: finite, |lat| ≤ 80°, |lon| ≤ 180°. The errors name the field
    /// (`lat_deg`, `lon_deg`) that is wrong.
    pub fn new(lat_deg: f64, lon_deg: f64) -> Result<GeoOrigin, FieldErrors> {
        let mut errors = FieldErrors::new();
        if !lat_deg.is_finite() || lat_deg.abs() > Self::MAX_ABS_LAT_DEG {
            errors.push(
                "lat_deg",
                format!(
                    "must be a number between -{0} and {0} (got {lat_deg})",
                    Self::MAX_ABS_LAT_DEG
                ),
            );
        }
        if !lon_deg.is_finite() || lon_deg.abs() > 180.0 {
            errors.push(
                "lon_deg",
                format!("must be a number between -180 and 180 (got {lon_deg})"),
            );
        }
        errors.or_ok(GeoOrigin { lat_deg, lon_deg })
    }

    /// The origin chosen when a situation gives its units in latitude and longitude
    /// without one: the map is laid so that the centre of the units' latitude/longitude
    /// box lies near the map's centre (50, 50) km, its corner 50√2 km to the south-west
    /// (azimuth 225°) of that centre. `points` are (lat, lon) degrees, already checked;
    /// `None` when there are none, or when the corner would be beyond ±80°.
    pub fn around(points: &[(f64, f64)], map_size_km: f64) -> Option<GeoOrigin> {
        let (lat_lo, lat_hi) = min_max(points.iter().map(|p| p.0))?;
        // Longitudes: the box's centre on the shorter side of the circle, so that units
        // on both sides of the antimeridian are centred between them.
        let lon0 = points[0].1;
        let rel = |lon: f64| (lon - lon0 + 180.0).rem_euclid(360.0) - 180.0;
        let (lon_lo, lon_hi) = min_max(points.iter().map(|p| rel(p.1)))?;
        let centre = (
            (lat_lo + lat_hi) / 2.0,
            wrap_lon(lon0 + (lon_lo + lon_hi) / 2.0),
        );
        let half = map_size_km / 2.0 * std::f64::consts::SQRT_2 * 1e3;
        let (lat, lon): (f64, f64) = wgs84().direct(centre.0, centre.1, 225.0, half);
        GeoOrigin::new(lat, wrap_lon(lon)).ok()
    }

    /// Latitude, degrees.
    pub fn lat_deg(&self) -> f64 {
        self.lat_deg
    }

    /// Longitude, degrees.
    pub fn lon_deg(&self) -> f64 {
        self.lon_deg
    }

    /// A map point (x east, y north, km) as `[lon, lat]` degrees (the GeoJSON order),
    /// exact. Longitude wraps into [-180, 180].
    pub fn to_lon_lat(&self, p: [f64; 2]) -> [f64; 2] {
        let s_m = (p[0] * p[0] + p[1] * p[1]).sqrt() * 1e3;
        if s_m == 0.0 {
            return [self.lon_deg, self.lat_deg];
        }
        let azi = p[0].atan2(p[1]).to_degrees();
        let (lat, lon): (f64, f64) = wgs84().direct(self.lat_deg, self.lon_deg, azi, s_m);
        [wrap_lon(lon), lat]
    }

    /// A map point as a GeoJSON position `[lon, lat]`, rounded to 1e-7° (about 1 cm):
    /// what every answer prints.
    pub fn position(&self, p: [f64; 2]) -> [f64; 2] {
        let [lon, lat] = self.to_lon_lat(p);
        [round7(lon), round7(lat)]
    }

    /// The map point (x east, y north, km) of a latitude and longitude, degrees: the
    /// inverse of [`GeoOrigin::to_lon_lat`], exact.
    pub fn to_map(&self, lat_deg: f64, lon_deg: f64) -> [f64; 2] {
        let (s_m, azi1, _azi2, _a12): (f64, f64, f64, f64) =
            wgs84().inverse(self.lat_deg, self.lon_deg, lat_deg, lon_deg);
        let (s, c) = azi1.to_radians().sin_cos();
        [s_m * s / 1e3, s_m * c / 1e3]
    }
}

/// Checks a unit's latitude and longitude: finite, |lat| ≤ 90°, |lon| ≤ 180°; the
/// errors name `lat_deg` and `lon_deg`.
pub fn check_lat_lon(lat_deg: f64, lon_deg: f64) -> FieldErrors {
    let mut errors = FieldErrors::new();
    if !lat_deg.is_finite() || lat_deg.abs() > 90.0 {
        errors.push(
            "lat_deg",
            format!("must be a number between -90 and 90 (got {lat_deg})"),
        );
    }
    if !lon_deg.is_finite() || lon_deg.abs() > 180.0 {
        errors.push(
            "lon_deg",
            format!("must be a number between -180 and 180 (got {lon_deg})"),
        );
    }
    errors
}

/// The mission's start on the clock (RFC 3339), which makes every mission time
/// absolute.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StartTime(time::OffsetDateTime);

impl StartTime {
    /// Latest start year accepted: every mission time after it still has a four-digit
    /// year in UTC, as RFC 3339 needs (the longest mission lasts days, not a year).
    pub const LAST_YEAR: i32 = 9998;

    /// Parses an RFC 3339 date-time (`2026-12-14T09:30:00Z`, `…+01:00`), held in UTC,
    /// between the years 0001 and [`StartTime::LAST_YEAR`].
    pub fn parse(s: &str) -> Result<StartTime, String> {
        // RFC 3339 allows a leap second (`23:59:60Z`); the mission's clock, as every
        // clock the outputs are read with, does not count them, and the parser would
        // read it as 23:59:59.999999999. Refused, so that no time is silently wrong.
        if s.get(17..19) == Some("60") && s.as_bytes().get(16) == Some(&b':') {
            return Err(format!(
                "{s} is a leap second, which the mission's clock does not count: start a second earlier or later"
            ));
        }
        let t = time::OffsetDateTime::parse(s, &time::format_description::well_known::Rfc3339)
            .map_err(|e| {
                format!("must be an RFC 3339 date-time such as 2026-12-14T09:30:00Z ({e})")
            })?;
        t.checked_to_offset(time::UtcOffset::UTC)
            .filter(|u| (1..=Self::LAST_YEAR).contains(&u.year()))
            .map(StartTime)
            .ok_or_else(|| {
                format!(
                    "must be between the years 0001 and {} in UTC (got {s})",
                    Self::LAST_YEAR
                )
            })
    }

    /// The time `t_s` seconds after the start, RFC 3339 in UTC (`Z`), to the
    /// millisecond at most.
    pub fn at(&self, t_s: f64) -> String {
        let ms = (t_s * 1e3).round() as i64;
        self.0
            .checked_add(time::Duration::milliseconds(ms))
            .and_then(|t| {
                t.format(&time::format_description::well_known::Rfc3339)
                    .ok()
            })
            // Unreachable within the accepted years: a mission is at most days long.
            .unwrap_or_else(|| format!("{ms} ms after the start"))
    }
}

fn min_max(v: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    v.fold(None, |acc, x| match acc {
        None => Some((x, x)),
        Some((lo, hi)) => Some((lo.min(x), hi.max(x))),
    })
}

fn wrap_lon(lon: f64) -> f64 {
    if (-180.0..=180.0).contains(&lon) {
        lon
    } else {
        (lon + 180.0).rem_euclid(360.0) - 180.0
    }
}

fn round7(v: f64) -> f64 {
    (v * 1e7).round() / 1e7
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hundred_km_north_along_the_meridian() {
        // 100 km of meridian arc north of 54° N on WGS 84 is 0.8983°; a sphere of the
        // mean radius would say 0.8993° (111 m further).
        let o = GeoOrigin::new(54.0, 10.0).unwrap();
        let [lon, lat] = o.to_lon_lat([0.0, 100.0]);
        assert!((lat - 54.898_3).abs() < 1e-3, "{lat}");
        assert!((lon - 10.0).abs() < 1e-12);
    }

    #[test]
    fn forward_then_inverse_is_the_identity() {
        for lat in [0.0, 45.0, -70.0, 80.0] {
            let o = GeoOrigin::new(lat, 179.9).unwrap();
            for p in [
                [0.0, 0.0],
                [100.0, 0.0],
                [0.0, 100.0],
                [63.2, 17.5],
                [100.0, 100.0],
            ] {
                let [lon2, lat2] = o.to_lon_lat(p);
                let q = o.to_map(lat2, lon2);
                assert!(
                    (q[0] - p[0]).abs() < 1e-9 && (q[1] - p[1]).abs() < 1e-9,
                    "{lat}: {p:?} -> {q:?}"
                );
            }
        }
    }

    #[test]
    fn origin_is_checked() {
        assert!(GeoOrigin::new(f64::NAN, 0.0).is_err());
        assert_eq!(GeoOrigin::new(85.0, 181.0).unwrap_err().len(), 2);
        assert!(GeoOrigin::new(-80.0, -180.0).is_ok());
        assert_eq!(check_lat_lon(91.0, f64::INFINITY).len(), 2);
    }

    #[test]
    fn longitude_wraps_at_the_antimeridian() {
        let o = GeoOrigin::new(0.0, 179.9).unwrap();
        let [lon, _] = o.position([50.0, 0.0]);
        assert!((-180.0..=-179.0).contains(&lon), "{lon}");
    }

    #[test]
    fn start_times_are_rfc_3339() {
        let t = StartTime::parse("2026-12-14T10:30:00+01:00").unwrap();
        assert_eq!(t.at(0.0), "2026-12-14T09:30:00Z");
        assert_eq!(t.at(148.0), "2026-12-14T09:32:28Z");
        assert_eq!(t.at(0.5), "2026-12-14T09:30:00.5Z");
        assert!(StartTime::parse("14/12/2026").is_err());
        assert!(StartTime::parse("2026-12-14").is_err());
        // Beyond the years RFC 3339 can write once the mission runs, or before year 1.
        assert!(StartTime::parse("9999-12-31T23:59:59Z").is_err());
        assert!(StartTime::parse("0000-01-01T00:00:00+01:00").is_err());
        let late = StartTime::parse("9998-12-31T23:58:00+14:00").unwrap();
        assert_eq!(late.at(4000.0), "9998-12-31T11:04:40Z");
    }

    #[test]
    fn the_default_origin_centres_the_units() {
        let pts = [(54.3, 10.1), (54.6, 10.6), (54.5, 10.3)];
        let o = GeoOrigin::around(&pts, 100.0).unwrap();
        let c = o.to_map(54.45, 10.35);
        assert!(
            (c[0] - 50.0).abs() < 1.0 && (c[1] - 50.0).abs() < 1.0,
            "{c:?}"
        );
        // Across the antimeridian the box is the short way round.
        let o = GeoOrigin::around(&[(0.0, 179.8), (0.0, -179.8)], 100.0).unwrap();
        let c = o.to_map(0.0, 180.0);
        assert!((c[0] - 50.0).abs() < 1.0, "{c:?}");
        assert!(GeoOrigin::around(&[], 100.0).is_none());
    }
}
