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
//! * [`dragline_bucket_3d_digging`] — the same bucket with what makes a real dragline bucket dig: a
//!   cutting lip ahead of the floor, inclined down into the ground at an attack angle (a
//!   [`DraglineLip`]: default 15 degrees below the floor, [`BUCKET_3D_LIP_ATTACK_DEG`], in the
//!   10-20 degrees of real lips; 40 mm long, [`BUCKET_3D_LIP_LENGTH`], our choice), and four
//!   triangular teeth in the lip's plane on its front edge (30 mm wide at the base, 30 mm long, 90 mm
//!   apart; our choice, the paper's teeth are not dimensioned in our copy). Same frame: the origin
//!   stays at the middle of the floor's front edge (the lip's heel); the lip's edge is at
//!   `x = 40 cos(a) mm, z = -40 sin(a) mm`, the teeth reach 30 mm further along the lip. Soil
//!   flowing over the lip's inclined upper face pushes it down and back: the wedge that pulls the
//!   bucket into the bed. The side plates are not extended over the lip.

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

/// The simplified 3D dragline bucket (see the module docs): 516 triangles, normals pointing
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

/// Length of the digging bucket's lip from the floor's front edge to its cutting edge, m (our choice).
pub const BUCKET_3D_LIP_LENGTH: f64 = 0.04;
/// Attack angle of the digging bucket's lip below the floor's plane, degrees (real lips: 10-20).
pub const BUCKET_3D_LIP_ATTACK_DEG: f64 = 15.0;
/// Number of teeth on the digging bucket's lip.
pub const BUCKET_3D_TEETH: u32 = 4;
/// Length of each tooth ahead of the lip's edge (in the lip's plane), m (our choice).
pub const BUCKET_3D_TOOTH_LENGTH: f64 = 0.03;

/// The lip and teeth of [`dragline_bucket_3d_digging`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DraglineLip {
    /// Angle of the lip below the floor's plane, degrees, in `[0, 60]` (positive: the edge down).
    pub attack_deg: f64,
    /// Length of the lip from the floor's front edge to its cutting edge, m (> 0).
    pub length: f64,
    /// With teeth: [`BUCKET_3D_TEETH`] triangles, one lip cell (30 mm) wide at the base and
    /// [`BUCKET_3D_TOOTH_LENGTH`] long, at the lip cells 0, 3, 6 and 9 of 10 across.
    pub teeth: bool,
}

impl Default for DraglineLip {
    fn default() -> Self {
        Self {
            attack_deg: BUCKET_3D_LIP_ATTACK_DEG,
            length: BUCKET_3D_LIP_LENGTH,
            teeth: true,
        }
    }
}

impl DraglineLip {
    /// The unit vector along the lip from the floor's front edge towards its cutting edge, in the
    /// bucket frame (x forward, z up): `(cos a, 0, -sin a)`.
    pub fn direction(&self) -> DVec3 {
        let a = self.attack_deg.to_radians();
        DVec3::new(a.cos(), 0.0, -a.sin())
    }

    /// The lowest point's depth below the floor's plane, m (the teeth's tips if any).
    pub fn drop(&self) -> f64 {
        let reach = self.length
            + if self.teeth {
                BUCKET_3D_TOOTH_LENGTH
            } else {
                0.0
            };
        -self.direction().z * reach
    }

    /// The forward reach of the lip (and teeth) ahead of the floor's front edge, m.
    pub fn reach(&self) -> f64 {
        let reach = self.length
            + if self.teeth {
                BUCKET_3D_TOOTH_LENGTH
            } else {
                0.0
            };
        self.direction().x * reach
    }
}

/// The digging bucket (see the module docs): [`dragline_bucket_3d`]'s 516 triangles, the lip
/// (2 x 10 cells, 40 triangles, welded to the floor's front edge) and the teeth (one triangle
/// each, welded to the lip's edge); normals into the bucket (up on the lip and teeth). An attack
/// angle outside `[0, 60]` degrees or a lip length that is not positive and finite is an error.
pub fn dragline_bucket_3d_digging(lip: DraglineLip) -> Result<MeshGeometry, WallError> {
    if !(0.0..=60.0).contains(&lip.attack_deg) {
        return Err(WallError::OutOfRange {
            field: "lip attack angle (deg)",
            value: lip.attack_deg,
            expected: "in [0, 60]",
        });
    }
    if !(lip.length.is_finite() && lip.length > 0.0) {
        return Err(WallError::OutOfRange {
            field: "lip length (m)",
            value: lip.length,
            expected: "positive and finite",
        });
    }
    let base = dragline_bucket_3d()?;
    let (mut vs, mut ts) = (base.vertices().to_vec(), base.elements().to_vec());
    let w = BUCKET_3D_WIDTH;
    let nw = 10;
    let corner = DVec3::new(0.0, -0.5 * w, 0.0);
    let u = lip.direction() * lip.length;
    let v = DVec3::Y * w;
    push_grid(&mut vs, &mut ts, corner, u, v, 2, nw);
    if lip.teeth {
        let tip = lip.direction() * (lip.length + BUCKET_3D_TOOTH_LENGTH);
        for j in [0u32, 3, 6, 9] {
            // the base's ends by the grid's own formula (the lip's edge vertices, bit for bit)
            let t0 = j as f64 / nw as f64;
            let t1 = (j + 1) as f64 / nw as f64;
            let k = vs.len() as u32;
            vs.push(corner + u * 1.0 + v * t0);
            vs.push(corner + u * 1.0 + v * t1);
            vs.push(corner + tip + v * (0.5 * (t0 + t1)));
            // winding as the lip's: normal along u x v (up)
            ts.push([k, k + 2, k + 1]);
        }
    }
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
        let d = dragline_bucket_3d_digging(DraglineLip::default()).unwrap();
        let sd = *d.stats();
        assert_eq!(sd.elements, 516 + 40 + 4);
        assert_eq!(sd.non_manifold_edges, 0);
        // welded: the lip shares the floor's 11 front vertices, each tooth two of the lip's edge
        assert_eq!(sd.vertices, s.vertices + 2 * 11 + 4);
        // the lowest point: the teeth's tips, 70 mm along the lip at 15 degrees below the floor
        let low = d
            .vertices()
            .iter()
            .map(|v| v.z)
            .fold(f64::INFINITY, f64::min);
        let drop = 0.07 * 15f64.to_radians().sin();
        assert!((low + drop).abs() < 1e-15, "{low}");
        assert!((DraglineLip::default().drop() - drop).abs() < 1e-15);
        let front = d
            .vertices()
            .iter()
            .map(|v| v.x)
            .fold(f64::NEG_INFINITY, f64::max);
        assert!((front - 0.07 * 15f64.to_radians().cos()).abs() < 1e-15);
        // the lip and teeth's normals point up (into the bucket side) and lean forward by the angle
        for n in &d.normals()[516..] {
            assert!((n.z - 15f64.to_radians().cos()).abs() < 1e-12, "{n}");
            assert!((n.x - 15f64.to_radians().sin()).abs() < 1e-12, "{n}");
        }
        for bad in [-1.0, 61.0, f64::NAN] {
            let lip = DraglineLip {
                attack_deg: bad,
                ..DraglineLip::default()
            };
            assert!(dragline_bucket_3d_digging(lip).is_err());
        }
        let p = bucket_profile_2d().unwrap();
        assert_eq!(p.stats().elements, 3);
        assert_eq!(p.stats().open_edges, 2);
    }
}
