//! Closest points on a triangle and on a segment, with the feature (face, edge, vertex) they
//! lie on.
//!
//! The triangle routine is the Voronoi-region walk of Ericson, *Real-Time Collision Detection*
//! (2005), section 5.1.5, followed by a snap: a face point within `SNAP` (relative, in
//! barycentric coordinates) of an edge is reported on that edge, and an edge point within `SNAP`
//! of an end on that vertex. The snap makes two coplanar neighbours agree about a point on their
//! shared edge (both say "edge", so the contact is counted once), whatever the rounding of
//! either's barycentric coordinates; it moves the reported point by at most `SNAP` x the edge
//! length, far below any tolerance of the contact force.

use glam::DVec3;

/// Relative snap tolerance (see the module docs).
pub(crate) const SNAP: f64 = 1e-11;

/// Where on an element the closest point lies. Edge and vertex numbers are local to the
/// element: triangle edge `k` joins corners `k` and `(k + 1) % 3`; a segment has corners 0 and 1.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub(crate) enum LocalFeature {
    /// The element's interior (a triangle's face, a segment's inside).
    Face,
    /// Triangle edge k.
    Edge(u8),
    /// Corner k.
    Vertex(u8),
}

/// Closest point of triangle (a, b, c) to p, and its feature.
#[inline]
pub(crate) fn closest_on_triangle(p: DVec3, a: DVec3, b: DVec3, c: DVec3) -> (DVec3, LocalFeature) {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(ap);
    let d2 = ac.dot(ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, LocalFeature::Vertex(0));
    }
    let bp = p - b;
    let d3 = ab.dot(bp);
    let d4 = ac.dot(bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (b, LocalFeature::Vertex(1));
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let t = d1 / (d1 - d3);
        return on_edge(a, ab, t, 0);
    }
    let cp = p - c;
    let d5 = ab.dot(cp);
    let d6 = ac.dot(cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (c, LocalFeature::Vertex(2));
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let t = d2 / (d2 - d6);
        // edge 2 runs c -> a: parameter from c is 1 - t
        return on_edge(c, a - c, 1.0 - t, 2);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let t = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return on_edge(b, c - b, t, 1);
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    let u = 1.0 - v - w;
    let q = a + ab * v + ac * w;
    // snap to a corner (two weights ~ 0) or an edge (the opposite corner's weight ~ 0)
    match (u < SNAP, v < SNAP, w < SNAP) {
        (false, true, true) => return (q, LocalFeature::Vertex(0)),
        (true, false, true) => return (q, LocalFeature::Vertex(1)),
        (true, true, false) => return (q, LocalFeature::Vertex(2)),
        _ => {}
    }
    if w < SNAP {
        return (q, LocalFeature::Edge(0));
    }
    if u < SNAP {
        return (q, LocalFeature::Edge(1));
    }
    if v < SNAP {
        return (q, LocalFeature::Edge(2));
    }
    (q, LocalFeature::Face)
}

/// Point at parameter t on edge k (from `start` along `dir`), snapped to its ends.
#[inline]
fn on_edge(start: DVec3, dir: DVec3, t: f64, k: u8) -> (DVec3, LocalFeature) {
    let q = start + dir * t;
    if t < SNAP {
        (q, LocalFeature::Vertex(k))
    } else if t > 1.0 - SNAP {
        (q, LocalFeature::Vertex((k + 1) % 3))
    } else {
        (q, LocalFeature::Edge(k))
    }
}

/// Closest point of segment (a, b) to p, and its feature (Face for the inside).
#[inline]
pub(crate) fn closest_on_segment(p: DVec3, a: DVec3, b: DVec3) -> (DVec3, LocalFeature) {
    let ab = b - a;
    let t = (p - a).dot(ab) / ab.length_squared();
    let q = a + ab * t.clamp(0.0, 1.0);
    if t < SNAP {
        (q, LocalFeature::Vertex(0))
    } else if t > 1.0 - SNAP {
        (q, LocalFeature::Vertex(1))
    } else {
        (q, LocalFeature::Face)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triangle_regions() {
        let (a, b, c) = (DVec3::ZERO, DVec3::X, DVec3::Y);
        let (q, f) = closest_on_triangle(DVec3::new(0.2, 0.3, 1.0), a, b, c);
        assert_eq!(f, LocalFeature::Face);
        assert!((q - DVec3::new(0.2, 0.3, 0.0)).length() < 1e-15);
        let (q, f) = closest_on_triangle(DVec3::new(0.5, -1.0, 0.5), a, b, c);
        assert_eq!(f, LocalFeature::Edge(0));
        assert!((q - DVec3::new(0.5, 0.0, 0.0)).length() < 1e-15);
        let (q, f) = closest_on_triangle(DVec3::new(1.0, 1.0, 0.0), a, b, c);
        assert_eq!(f, LocalFeature::Edge(1));
        assert!((q - DVec3::new(0.5, 0.5, 0.0)).length() < 1e-15);
        let (q, f) = closest_on_triangle(DVec3::new(-1.0, 0.5, 0.0), a, b, c);
        assert_eq!(f, LocalFeature::Edge(2));
        assert!((q - DVec3::new(0.0, 0.5, 0.0)).length() < 1e-15);
        assert_eq!(
            closest_on_triangle(DVec3::new(-1.0, -1.0, 0.0), a, b, c).1,
            LocalFeature::Vertex(0)
        );
        assert_eq!(
            closest_on_triangle(DVec3::new(2.0, -0.1, 0.0), a, b, c).1,
            LocalFeature::Vertex(1)
        );
        assert_eq!(
            closest_on_triangle(DVec3::new(-0.1, 2.0, 0.0), a, b, c).1,
            LocalFeature::Vertex(2)
        );
        // exactly above an edge: snapped to the edge from the face side
        assert_eq!(
            closest_on_triangle(DVec3::new(0.5, 0.0, 1.0), a, b, c).1,
            LocalFeature::Edge(0)
        );
    }

    #[test]
    fn segment_regions() {
        let (a, b) = (DVec3::ZERO, DVec3::X);
        assert_eq!(
            closest_on_segment(DVec3::new(0.5, 1.0, 0.0), a, b).1,
            LocalFeature::Face
        );
        assert_eq!(
            closest_on_segment(DVec3::new(-0.5, 1.0, 0.0), a, b),
            (a, LocalFeature::Vertex(0))
        );
        assert_eq!(
            closest_on_segment(DVec3::new(1.5, 1.0, 0.0), a, b),
            (b, LocalFeature::Vertex(1))
        );
    }
}
