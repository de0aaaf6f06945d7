//! Procedural geometry: boxes, gridded rectangles, and the buckets of Coetzee & Els (2009).
//!
//! The paper gives no drawing with every dimension, so where it is silent the choice is ours and
//! stated here.
//!
//! * [`bucket_profile_2d`] — the 2D bucket of section 5 (Figure 12): the figure shows a 200 mm
//!   and a 100 mm dimension; we take a 200 mm long floor (cutting lip at the front, the drag
//!   direction +x) and a 100 mm high back plate, with a 30 mm 45-degree chamfer at the heel
//!   (section 6.3 replaced the rounds of the real bucket with chamfers; we do the same here).
//!   Local frame: origin at the lip, x forward (drag direction), y up; the plates are lines
//!   touched from both sides.
//! * [`dragline_bucket_3d`] — the simplified 1:18 dragline bucket of section 6.3: about 300 mm
//!   long and wide with a 175 mm fill height (section 6.2), an open front (the mouth, facing +x)
//!   and an open top, floor, two sides and a back plate of zero thickness, gridded to about 500
//!   triangles (the paper's simplified bucket had 520 walls). Local frame: origin at the middle
//!   of the lip, x forward, y across, z up. The arch, the teeth and the chains are left out (the
//!   paper removed the arch and the top rail too).

use crate::{MeshGeometry, WallError};
use glam::{DVec2, DVec3};

/// Appends a `nu x nv` grid of the parallelogram `corner + s u + t v` (s, t in [0, 1]) as
/// triangles, winding so that the normal is along `u x v`. Grid points are computed by one
/// formula, so two panels that share an edge with the same subdivision share its vertices bit
/// for bit (and are welded into one surface).
pub fn push_grid(
    vertices: &mut Vec<DVec3>,
    triangles: &mut Vec<[u32; 3]>,
    corner: DVec3,
    u: DVec3,
    v: DVec3,
    nu: u32,
    nv: u32,
) {
    let base = vertices.len() as u32;
    for j in 0..=nv {
        for i in 0..=nu {
            let s = i as f64 / nu as f64;
            let t = j as f64 / nv as f64;
            vertices.push(corner + u * s + v * t);
        }
    }
    let id = |i: u32, j: u32| base + j * (nu + 1) + i;
    for j in 0..nv {
        for i in 0..nu {
            triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
            triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
        }
    }
}

/// A flat rectangle `corner + s u + t v` as a `nu x nv` grid of triangles (normal `u x v`).
pub fn rectangle_mesh(
    corner: DVec3,
    u: DVec3,
    v: DVec3,
    nu: u32,
    nv: u32,
) -> Result<MeshGeometry, WallError> {
    let (mut vs, mut ts) = (Vec::new(), Vec::new());
    push_grid(&mut vs, &mut ts, corner, u, v, nu.max(1), nv.max(1));
    MeshGeometry::triangles(vs, ts)
}

/// A closed axis-aligned box from `lo` to `hi` (m), 12 triangles, normals pointing out.
pub fn box_mesh(lo: DVec3, hi: DVec3) -> Result<MeshGeometry, WallError> {
    let d = hi - lo;
    let (x, y, z) = (DVec3::X * d.x, DVec3::Y * d.y, DVec3::Z * d.z);
    let (mut vs, mut ts) = (Vec::new(), Vec::new());
    // each face: u x v points out
    push_grid(&mut vs, &mut ts, lo, y, x, 1, 1); // bottom, -z
    push_grid(&mut vs, &mut ts, lo + z, x, y, 1, 1); // top, +z
    push_grid(&mut vs, &mut ts, lo, x, z, 1, 1); // front, -y
    push_grid(&mut vs, &mut ts, lo + y, z, x, 1, 1); // back, +y
    push_grid(&mut vs, &mut ts, lo, z, y, 1, 1); // left, -x
    push_grid(&mut vs, &mut ts, lo + x, y, z, 1, 1); // right, +x
    MeshGeometry::triangles(vs, ts)
}

/// Floor length of the 2D bucket, m (Figure 12).
pub const BUCKET_2D_LENGTH: f64 = 0.2;
/// Back-plate height of the 2D bucket, m (Figure 12).
pub const BUCKET_2D_HEIGHT: f64 = 0.1;
/// Heel chamfer of the 2D bucket (each leg), m (our choice).
pub const BUCKET_2D_CHAMFER: f64 = 0.03;

/// The 2D bucket profile of Figure 12 (see the module docs): lip at the origin, floor back to
/// the chamfered heel, back plate up to 100 mm.
pub fn bucket_profile_2d() -> Result<MeshGeometry, WallError> {
    let (l, h, c) = (BUCKET_2D_LENGTH, BUCKET_2D_HEIGHT, BUCKET_2D_CHAMFER);
    MeshGeometry::polyline_path(
        &[
            DVec2::new(0.0, 0.0),
            DVec2::new(-l + c, 0.0),
            DVec2::new(-l, c),
            DVec2::new(-l, h),
        ],
        false,
    )
}

/// Length (front to back) of the 3D dragline bucket, m (section 6.2).
pub const BUCKET_3D_LENGTH: f64 = 0.3;
/// Width of the 3D dragline bucket, m (section 6.2).
pub const BUCKET_3D_WIDTH: f64 = 0.3;
/// Fill height (side and back plates) of the 3D dragline bucket, m (section 6.2).
pub const BUCKET_3D_HEIGHT: f64 = 0.175;

/// The simplified 3D dragline bucket (see the module docs): 504 triangles, normals pointing
/// into the bucket.
pub fn dragline_bucket_3d() -> Result<MeshGeometry, WallError> {
    let (l, w, h) = (BUCKET_3D_LENGTH, BUCKET_3D_WIDTH, BUCKET_3D_HEIGHT);
    let (nl, nw, nh) = (9, 10, 6);
    let (mut vs, mut ts) = (Vec::new(), Vec::new());
    let rear_left = DVec3::new(-l, -0.5 * w, 0.0);
    let x = DVec3::X * l;
    let y = DVec3::Y * w;
    let z = DVec3::Z * h;
    // floor (normal +z), left side (normal +y), right side (normal -y), back (normal +x)
    push_grid(&mut vs, &mut ts, rear_left, x, y, nl, nw);
    push_grid(&mut vs, &mut ts, rear_left, z, x, nh, nl);
    push_grid(&mut vs, &mut ts, rear_left + y, x, z, nl, nh);
    push_grid(&mut vs, &mut ts, rear_left, y, z, nw, nh);
    MeshGeometry::triangles(vs, ts)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_is_closed_and_outward() {
        let b = box_mesh(DVec3::ZERO, DVec3::new(1.0, 2.0, 3.0)).unwrap();
        let s = b.stats();
        assert_eq!(
            (s.elements, s.vertices, s.edges, s.open_edges),
            (12, 8, 18, 0)
        );
        // a convex closed surface is one region from outside
        assert_eq!(s.front_regions, 1);
        let c = DVec3::new(0.5, 1.0, 1.5);
        for (e, n) in b.elements().iter().zip(b.normals()) {
            let p = b.vertices()[e[0] as usize];
            assert!(n.dot(p - c) > 0.0, "normal {n} points in");
        }
    }

    #[test]
    fn buckets_have_the_documented_size() {
        let b = dragline_bucket_3d().unwrap();
        let s = *b.stats();
        assert_eq!(s.elements, 516);
        assert_eq!(s.non_manifold_edges, 0);
        // the side and back panels meet the floor along shared (welded) edges
        let lo = b.vertices().iter().fold(DVec3::INFINITY, |a, v| a.min(*v));
        let hi = b
            .vertices()
            .iter()
            .fold(DVec3::NEG_INFINITY, |a, v| a.max(*v));
        assert!((hi - lo - DVec3::new(0.3, 0.3, 0.175)).length() < 1e-15);
        // from inside, floor, sides and back are separate (concave corners) regions
        assert!(s.front_regions >= 4);
        let p = bucket_profile_2d().unwrap();
        assert_eq!(p.stats().elements, 3);
        assert_eq!(p.stats().open_edges, 2);
    }
}
