//! Lines and rings cut at the antimeridian, as RFC 7946 §3.1.9 asks: a geometry that
//! crosses longitude ±180° is written as parts that each stay on one side (a
//! `MultiLineString`, a `MultiPolygon`), so that a map does not draw a line the long
//! way round the Earth. A step between two positions crosses when their longitudes
//! differ by more than 180°; the crossing's latitude is interpolated along the step.
//! Pure; positions are `[lon, lat]` degrees.

use super::geojson::Position;

/// Where the step from `a` to `b` crosses the antimeridian, if it does: the latitude,
/// the side (`180` or `-180`) `a` is on, and the fraction of the step.
fn crossing(a: Position, b: Position) -> Option<(f64, f64, f64)> {
    let d = b[0] - a[0];
    if d.abs() <= 180.0 {
        return None;
    }
    // `b` unwrapped onto `a`'s side.
    let (side, b_lon) = if d < 0.0 {
        (180.0, b[0] + 360.0)
    } else {
        (-180.0, b[0] - 360.0)
    };
    if b_lon == a[0] {
        // From +180 to −180 (or back): the same meridian, no crossing to cut.
        return None;
    }
    let t = (side - a[0]) / (b_lon - a[0]);
    Some((a[1] + t * (b[1] - a[1]), side, t))
}

/// A line's parts, each on one side of the antimeridian (one part when it does not
/// cross), with the fraction along its step of every vertex added: `(parts,
/// inserted)` where `inserted[k]` is `(index of the step's first vertex, fraction)`
/// for every added vertex, in order, so callers can interpolate what they carry per
/// vertex (times).
pub fn split_line(line: &[Position]) -> (Vec<Vec<Position>>, Vec<(usize, f64)>) {
    let mut parts = vec![vec![line[0]]];
    let mut inserted = Vec::new();
    for (k, w) in line.windows(2).enumerate() {
        if let Some((lat, side, t)) = crossing(w[0], w[1]) {
            parts.last_mut().expect("a part").push([side, lat]);
            parts.push(vec![[-side, lat]]);
            inserted.push((k, t));
            inserted.push((k, t));
        }
        parts.last_mut().expect("a part").push(w[1]);
    }
    (parts, inserted)
}

/// A closed ring's parts, each a closed ring on one side of the antimeridian (the
/// ring itself when it does not cross). Every part keeps the ring's orientation: its
/// vertices in the ring's order, closed along the antimeridian. For rings that cross
/// it an even number of times without enclosing a pole, which range rings of a map
/// at most a few hundred km wide are.
pub fn split_ring(ring: &[Position]) -> Vec<Vec<Position>> {
    let (parts, _) = split_line(ring);
    if parts.len() == 1 {
        return parts;
    }
    // The ring's last part continues its first (the ring is closed).
    let mut parts = parts;
    let last = parts.pop().expect("parts");
    let first = &mut parts[0];
    let mut joined = last;
    joined.pop();
    joined.extend(first.iter().copied());
    *first = joined;
    // Each part now starts and ends on the antimeridian: closed along it.
    parts
        .into_iter()
        .map(|mut p| {
            if p.first() != p.last() {
                let start = p[0];
                p.push(start);
            }
            p
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_line_across_the_antimeridian_is_cut_there() {
        let line = [[179.9, 10.0], [-179.9, 10.2], [-179.7, 10.4]];
        let (parts, inserted) = split_line(&line);
        assert_eq!(parts.len(), 2);
        assert_eq!(parts[0].last().unwrap()[0], 180.0);
        assert_eq!(parts[1][0][0], -180.0);
        assert!((parts[0].last().unwrap()[1] - 10.1).abs() < 1e-9);
        assert_eq!(inserted, vec![(0, 0.5), (0, 0.5)]);
        assert!(parts.iter().flatten().all(|p| p[0].abs() <= 180.0));
        // A step from +180 to −180 stays on the meridian: nothing to cut, no NaN.
        let (on, added) = split_line(&[[180.0, 1.0], [-180.0, 2.0]]);
        assert_eq!(on.len(), 1);
        assert!(added.is_empty());
        // One that does not cross is as it was.
        let (same, none) = split_line(&[[10.0, 1.0], [11.0, 2.0]]);
        assert_eq!(same, vec![vec![[10.0, 1.0], [11.0, 2.0]]]);
        assert!(none.is_empty());
    }

    #[test]
    fn a_ring_across_the_antimeridian_becomes_two_closed_rings() {
        // A square around (180, 0), counter-clockwise.
        let ring = [
            [179.0, -1.0],
            [-179.0, -1.0],
            [-179.0, 1.0],
            [179.0, 1.0],
            [179.0, -1.0],
        ];
        let parts = split_ring(&ring);
        assert_eq!(parts.len(), 2);
        for p in &parts {
            assert_eq!(p.first(), p.last(), "closed");
            let east = p.iter().all(|q| q[0] >= 179.0);
            let west = p.iter().all(|q| q[0] <= -179.0);
            assert!(east || west, "{p:?}");
            // Counter-clockwise: positive shoelace area.
            let area: f64 = p
                .windows(2)
                .map(|w| w[0][0] * w[1][1] - w[1][0] * w[0][1])
                .sum();
            assert!(area > 0.0, "{p:?}");
        }
    }
}
