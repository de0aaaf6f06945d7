//! Built-in templates: the paper's corn (2D) and gravel (3D) clumps.
//!
//! The paper's Figures 2 and 19-21 are unreadable in our copy, so the numbers are chosen here
//! and documented; each function says where they come from.

use crate::generate::{ShapeDistribution, SizeDistribution};
use crate::{ClumpError, ClumpTemplate};
use dem_core::{DVec2, DVec3, D2, D3};

/// Maize kernel length, m (about 12 mm; Coetzee & Els 2009, section 3.1, "tear-drop" grain).
pub const CORN_LENGTH: f64 = 12e-3;
/// Maize kernel width, m (about 8 mm).
pub const CORN_WIDTH: f64 = 8e-3;
/// Radius of the corn clump's small disc, m: 2.5 mm, chosen so the tip is about 5/8 of the
/// width (a tear-drop rather than a peanut).
pub const CORN_TIP_RADIUS: f64 = 2.5e-3;

/// Corn (2D): the tear-drop of two discs, a large disc of radius `CORN_WIDTH / 2` = 4 mm at the
/// origin and a small disc of radius 2.5 mm on +x at `CORN_LENGTH - 4 - 2.5` = 5.5 mm, so the
/// clump is 12 mm long and 8 mm wide (the discs overlap by 1 mm).
pub fn corn() -> ClumpTemplate<D2> {
    let r1 = 0.5 * CORN_WIDTH;
    let d = CORN_LENGTH - r1 - CORN_TIP_RADIUS;
    ClumpTemplate::new(
        "corn",
        vec![DVec2::ZERO, DVec2::new(d, 0.0)],
        vec![r1, CORN_TIP_RADIUS],
    )
    .expect("valid built-in template")
}

/// The corn size distribution: as the paper does, member radii drawn from a uniform range;
/// here the large disc's radius uniform in [3.6, 4.4] mm (4 mm +- 10 %), the whole clump
/// scaled with it (the shape is kept).
pub fn corn_size() -> SizeDistribution {
    SizeDistribution::UniformRadius {
        min: 3.6e-3,
        max: 4.4e-3,
    }
}

/// Member radius of the gravel templates as built, m (5 mm); samples rescale them.
pub const GRAVEL_RADIUS: f64 = 5e-3;

/// Gravel shape 1: three aligned equal spheres at centre spacing 1.2 r, so length / width =
/// (2.4 r + 2 r) / 2 r = 2.2 (> 2, as the paper asks); the outer two do not touch (2.4 r > 2 r),
/// so the mass properties are exact.
pub fn gravel_elongated() -> ClumpTemplate<D3> {
    let r = GRAVEL_RADIUS;
    ClumpTemplate::new(
        "gravel_elongated",
        vec![
            DVec3::new(-1.2 * r, 0.0, 0.0),
            DVec3::ZERO,
            DVec3::new(1.2 * r, 0.0, 0.0),
        ],
        vec![r; 3],
    )
    .expect("valid built-in template")
}

/// Gravel shape 2: a pyramid of four equal spheres on the vertices of a regular tetrahedron of
/// edge 1.8 r (pairs overlap; no three share a point since the face circumradius
/// 1.8 r / sqrt 3 = 1.04 r exceeds r, so the mass properties are exact).
pub fn gravel_pyramid() -> ClumpTemplate<D3> {
    let r = GRAVEL_RADIUS;
    let e = 1.8 * r;
    let h = e * (2.0f64 / 3.0).sqrt();
    let rc = e / 3.0f64.sqrt();
    let base: Vec<DVec3> = (0..3)
        .map(|k| {
            let a = k as f64 * 2.0 * std::f64::consts::PI / 3.0;
            DVec3::new(rc * a.cos(), rc * a.sin(), 0.0)
        })
        .collect();
    ClumpTemplate::new(
        "gravel_pyramid",
        vec![base[0], base[1], base[2], DVec3::new(0.0, 0.0, h)],
        vec![r; 4],
    )
    .expect("valid built-in template")
}

/// Gravel shape 3: a flat group of four equal spheres in one plane, a 60-degree rhombus of edge
/// 1.8 r (two equilateral triangles). Length along the long diagonal `sqrt 3 x 1.8 r + 2 r`
/// = 5.12 r, width `1.8 r + 2 r` = 3.8 r, height 2 r: length / width = 1.35 (< 2) and
/// length / height = 2.56 (> 2), as the paper asks. No three spheres share a point.
pub fn gravel_flat() -> ClumpTemplate<D3> {
    let r = GRAVEL_RADIUS;
    let d = 1.8 * r;
    let s = 3.0f64.sqrt() / 2.0 * d;
    ClumpTemplate::new(
        "gravel_flat",
        vec![
            DVec3::ZERO,
            DVec3::new(d, 0.0, 0.0),
            DVec3::new(0.5 * d, s, 0.0),
            DVec3::new(1.5 * d, s, 0.0),
        ],
        vec![r; 4],
    )
    .expect("valid built-in template")
}

/// Gravel shape 4: one sphere.
pub fn gravel_sphere() -> ClumpTemplate<D3> {
    ClumpTemplate::single("gravel_sphere", GRAVEL_RADIUS).expect("valid built-in template")
}

/// The gravel sieves of Coetzee & Els 2009, section 6.1, m: 9.5, 13.2, 19, 26.5, 37.5 mm.
pub const GRAVEL_SIEVES: [f64; 5] = [9.5e-3, 13.2e-3, 19.0e-3, 26.5e-3, 37.5e-3];

/// Cumulative fraction passing each of [`GRAVEL_SIEVES`]: 0, 0.10, 0.45, 0.85, 1. Figure 21 is
/// unreadable in our copy; these are a stand-in for a crushed rock from a roller mill with a
/// 25 mm gap (most of the mass between 13.2 and 26.5 mm). Replace them with measured values.
pub const GRAVEL_PASSING: [f64; 5] = [0.0, 0.10, 0.45, 0.85, 1.0];

/// Fractions (by count) of the four gravel shapes, in the order elongated, pyramid, flat,
/// sphere: 0.30, 0.25, 0.25, 0.20. Figure 20 is unreadable in our copy; a stand-in.
pub const GRAVEL_FRACTIONS: [f64; 4] = [0.30, 0.25, 0.25, 0.20];

/// The gravel shape distribution: the four shapes with [`GRAVEL_FRACTIONS`], each with the
/// piecewise-linear sieve distribution [`GRAVEL_SIEVES`] / [`GRAVEL_PASSING`] of its sieve size.
pub fn gravel_distribution() -> Result<ShapeDistribution<D3>, ClumpError> {
    let size = SizeDistribution::sieve(GRAVEL_SIEVES.to_vec(), GRAVEL_PASSING.to_vec())?;
    ShapeDistribution::new(
        [
            gravel_elongated(),
            gravel_pyramid(),
            gravel_flat(),
            gravel_sphere(),
        ]
        .into_iter()
        .zip(GRAVEL_FRACTIONS)
        .map(|(t, f)| (t, f, size.clone()))
        .collect(),
    )
}
