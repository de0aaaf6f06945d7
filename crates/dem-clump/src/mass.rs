//! [`MassProperties`] of a clump: mass, centre of mass, inertia tensor, principal frame,
//! extents and aspect ratios.

use crate::union::{exact_moments, grid_moments};
use crate::{ClumpDim, ClumpError, ClumpTemplate, Moments, SymMat3};
use dem_core::{check_positive, Dim};
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// How the mass of overlapping members is counted.
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum MassMethod {
    /// The solid union of the members, the overlap counted once (the physical body). Exact
    /// (closed forms) when no three members share a point: one ball, disjoint balls, any number
    /// of balls overlapping in pairs only (ball moments minus two-ball lenses, each lens the
    /// two caps cut by the radical plane). Otherwise a column quadrature with
    /// [`MassMethod::DEFAULT_CELLS`] cells per axis ([`MassMethod::DEFAULT_CELLS_2D`] in 2D).
    /// The default.
    #[default]
    Union,
    /// The union always by quadrature, with this many cells per axis (>= 2).
    UnionQuadrature {
        /// Cells per axis.
        cells: usize,
    },
    /// PFC's option: every member contributes its full mass and inertia (parallel axes), so
    /// an overlap counts once per member covering it. Heavier than the solid union and with a
    /// larger inertia: for two equal spheres at a centre distance of one radius the mass is
    /// 18 % above the union's (lens volume 5/12 pi r^3 counted twice). Calibrations done with
    /// PFC clumps of this kind carry that mass; the union is the body as drawn.
    SumOfMembers,
}

impl MassMethod {
    /// Cells per axis of the quadrature used by [`MassMethod::Union`] in 3D when a closed form
    /// does not apply: 256 (65 000 columns), for a relative error of 1e-5 to 5e-5 in volume and
    /// principal moments (measured against the exact lens: 2.3e-5 and 5.1e-5; 5.6e-5 and 1.4e-4
    /// at 128 cells; 3.7e-6 and 9.5e-6 at 512).
    pub const DEFAULT_CELLS: usize = 256;
    /// The same for 2D: 8192 strips (the quadrature is one-dimensional), for a relative error
    /// of about 1e-6 (measured: 3e-8 in area, 7.7e-7 in the polar moment; 2e-6 and 3.7e-6 at
    /// 4096).
    pub const DEFAULT_CELLS_2D: usize = 8192;
}

/// How the numbers of a [`MassProperties`] were obtained.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum MassAccuracy {
    /// Closed forms: exact to round-off.
    Exact,
    /// Column quadrature with `cells` per axis. `relative_error_estimate` is the relative change
    /// of the volume and of the largest principal moment when the grid is halved (the larger of
    /// the two); the tests show it bounds the true error from above.
    Quadrature {
        /// Cells per axis.
        cells: usize,
        /// Estimated relative error (dimensionless).
        relative_error_estimate: f64,
    },
    /// PFC sum of members (exact for that definition).
    SumOfMembers,
}

/// Mass properties of a clump template (SI units; frames named below).
///
/// The *template frame* is the one the template's offsets are given in. The *body frame* has
/// its origin at the centre of mass and its axes along the principal axes: 3D ascending
/// principal moments (axis 1 the smallest moment, the long axis); 2D axis 1 along the larger
/// in-plane second moment (the long axis).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct MassProperties<D: Dim> {
    /// How the numbers were obtained.
    pub accuracy: MassAccuracy,
    /// Density, kg/m^3.
    pub density: f64,
    /// Volume, m^3 (2D: area x depth).
    pub volume: f64,
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass in the template frame, m.
    pub centre_of_mass: D::Vector,
    /// Central mass second moment `integral q q^T dm` in the template frame, kg m^2 (2D: in-plane
    /// entries only).
    pub second_moment: SymMat3,
    /// Principal moments of inertia, kg m^2: 3D ascending `I1 <= I2 <= I3`; 2D the polar moment
    /// about z.
    pub principal_inertia: D::AngVector,
    /// Rotation from the body (principal) frame to the template frame.
    pub principal_orientation: D::Rotation,
    /// Member centres in the body frame (relative to the centre of mass, along the principal
    /// axes), m.
    pub body_offsets: Vec<D::Vector>,
    /// Member radii, m.
    pub radii: Vec<f64>,
    /// Extent of the members along principal axes 1, 2, 3 (max minus min of `x.e +- r`), m
    /// (2D: the third is 0).
    pub extents: [f64; 3],
}

impl<D: ClumpDim> MassProperties<D> {
    /// Computes the properties (see [`ClumpTemplate::mass_properties`]).
    pub fn compute(
        t: &ClumpTemplate<D>,
        density: f64,
        depth: f64,
        method: MassMethod,
    ) -> Result<Self, ClumpError> {
        check_positive("density", density)?;
        let depth = if D::PLANAR {
            check_positive("depth", depth)?
        } else {
            1.0
        };
        // moments about the members' mean centre, so that the central second moment does not
        // lose digits to a far-away template origin
        let c_ref = t
            .offsets()
            .iter()
            .fold(DVec3::ZERO, |a, o| a + D::to_3d(*o))
            / t.len() as f64;
        let c: Vec<DVec3> = t.offsets().iter().map(|o| D::to_3d(*o) - c_ref).collect();
        let r = t.radii();
        let quad = |cells: usize| -> (Moments, MassAccuracy) {
            let fine = grid_moments(&c, r, D::PLANAR, cells);
            let coarse = grid_moments(&c, r, D::PLANAR, (cells / 2).max(1));
            // twice the change on halving the grid: the convergence is erratic (sign changes as
            // cells cross the silhouette), and the factor 2 keeps the estimate above the true
            // error in every case measured (see the tests)
            let ev = 2.0 * ((fine.volume - coarse.volume) / fine.volume).abs();
            let big = |m: &Moments| {
                let s = m.central_second();
                if D::PLANAR {
                    s.trace()
                } else {
                    s.inertia_from_second_moment().eigen().0[2]
                }
            };
            let ei = 2.0 * ((big(&fine) - big(&coarse)) / big(&fine)).abs();
            (
                fine,
                MassAccuracy::Quadrature {
                    cells,
                    relative_error_estimate: ev.max(ei),
                },
            )
        };
        let (m, accuracy) = match method {
            MassMethod::SumOfMembers => {
                let mut m = Moments::default();
                for (ck, &rk) in c.iter().zip(r) {
                    m = m + Moments::ball(*ck, rk, D::PLANAR);
                }
                (m, MassAccuracy::SumOfMembers)
            }
            MassMethod::Union => match exact_moments(&c, r, D::PLANAR) {
                Some(m) => (m, MassAccuracy::Exact),
                None => quad(if D::PLANAR {
                    MassMethod::DEFAULT_CELLS_2D
                } else {
                    MassMethod::DEFAULT_CELLS
                }),
            },
            MassMethod::UnionQuadrature { cells } => {
                if cells < 2 {
                    return Err(ClumpError::InvalidTemplate {
                        name: t.name().to_string(),
                        reason: format!("quadrature cells = {cells}: must be >= 2"),
                    });
                }
                quad(cells)
            }
        };
        let rho = density * depth;
        let com3 = m.centroid();
        let second = m.central_second() * rho;
        let (principal, q, axes) = D::principal(&second);
        let rt = axes.transpose();
        let body3: Vec<DVec3> = c.iter().map(|ck| rt * (*ck - com3)).collect();
        let mut extents = [0.0; 3];
        for (k, e) in extents
            .iter_mut()
            .enumerate()
            .take(if D::PLANAR { 2 } else { 3 })
        {
            let lo = body3
                .iter()
                .zip(r)
                .map(|(b, rr)| b[k] - rr)
                .fold(f64::INFINITY, f64::min);
            let hi = body3
                .iter()
                .zip(r)
                .map(|(b, rr)| b[k] + rr)
                .fold(f64::NEG_INFINITY, f64::max);
            *e = hi - lo;
        }
        Ok(Self {
            accuracy,
            density,
            volume: m.volume * depth,
            mass: m.volume * rho,
            centre_of_mass: D::from_3d(com3 + c_ref),
            second_moment: second,
            principal_inertia: principal,
            principal_orientation: q,
            body_offsets: body3.into_iter().map(D::from_3d).collect(),
            radii: r.to_vec(),
            extents,
        })
    }

    /// The inertia tensor about the centre of mass in the template frame, kg m^2: 3D
    /// `tr(C) I - C`; 2D only `zz` (the polar moment) is set, the rest is 0.
    pub fn inertia_tensor(&self) -> SymMat3 {
        if D::PLANAR {
            SymMat3::diagonal(0.0, 0.0, self.second_moment.trace())
        } else {
            self.second_moment.inertia_from_second_moment()
        }
    }

    /// Length, width, height: the extents along the principal axes sorted from largest to
    /// smallest, m (2D: height 0).
    pub fn dimensions(&self) -> [f64; 3] {
        let mut e = self.extents;
        e.sort_by(|a, b| b.total_cmp(a));
        e
    }

    /// Length / width (>= 1).
    pub fn aspect_length_width(&self) -> f64 {
        let [l, w, _] = self.dimensions();
        l / w
    }

    /// Length / height (>= 1; 3D only, NaN in 2D).
    pub fn aspect_length_height(&self) -> f64 {
        let [l, _, h] = self.dimensions();
        if D::PLANAR {
            f64::NAN
        } else {
            l / h
        }
    }

    /// The sieve size, m: the second-largest principal extent (the width), the smallest square
    /// aperture a particle passes lying flat with its length across the mesh (the usual
    /// convention for sieving, which sorts by the intermediate dimension). One sphere: its
    /// diameter. 2D: the smaller of the two extents.
    pub fn sieve_size(&self) -> f64 {
        self.dimensions()[1]
    }

    /// The properties of the template scaled by `factor` (> 0): lengths `f`, volume and mass
    /// `f^3` (2D `f^2`), inertia `f^5` (2D `f^4`). Exact: the shape is the same.
    pub fn scaled(&self, factor: f64) -> Result<Self, ClumpError> {
        check_positive("scale factor", factor)?;
        let fv = D::volume_scale(factor);
        let fi = fv * factor * factor;
        Ok(Self {
            accuracy: self.accuracy,
            density: self.density,
            volume: self.volume * fv,
            mass: self.mass * fv,
            centre_of_mass: self.centre_of_mass * factor,
            second_moment: self.second_moment * fi,
            principal_inertia: self.principal_inertia * fi,
            principal_orientation: self.principal_orientation,
            body_offsets: self.body_offsets.iter().map(|b| *b * factor).collect(),
            radii: self.radii.iter().map(|r| r * factor).collect(),
            extents: self.extents.map(|e| e * factor),
        })
    }

    /// Smallest principal moment, kg m^2 (2D: the polar moment).
    pub fn min_principal_inertia(&self) -> f64 {
        use dem_core::VecOps;
        (0..D::AngVector::COMPONENTS)
            .map(|k| self.principal_inertia.get(k))
            .fold(f64::INFINITY, f64::min)
    }

    /// A lower bound of the effective mass of any contact on the clump, kg: the mass
    /// `1 / (1/M + v . I^-1 v)`, `v = c x n`, that a unit force along `n` at the contact point
    /// `c` (relative to the centre of mass) accelerates, minimised over every point of the
    /// surface and every direction. Two facts bound `v`: `|v| <= |c| <= l` (the
    /// [`bounding_radius`]), and its component along principal axis `k` is at most `d_k`, the
    /// largest distance of a surface point from that axis (over the members: distance of the
    /// centre from the axis + radius). The largest `sum_k v_k^2 / I_k` under both is found by
    /// giving `v_k^2 = min(d_k^2, what is left of l^2)` to the axes in ascending order of `I_k`.
    /// In 2D (one axis) and for one sphere this is `1 / (1/M + l^2 / I_min)`; for elongated 3D
    /// clumps it is several times larger (the long axis has a small moment but a short lever).
    /// The stable time step uses it.
    ///
    /// [`bounding_radius`]: MassProperties::bounding_radius
    pub fn min_contact_mass(&self) -> f64 {
        let inertia = D::ang_to_3d(self.principal_inertia);
        let mut axes: Vec<(f64, f64)> = (0..3)
            .filter(|&k| inertia[k] > 0.0) // 2D: only the z axis rotates
            .map(|k| {
                let d = self
                    .body_offsets
                    .iter()
                    .zip(&self.radii)
                    .map(|(o, r)| {
                        let o = D::to_3d(*o);
                        (o.length_squared() - o[k] * o[k]).max(0.0).sqrt() + r
                    })
                    .fold(0.0, f64::max);
                (inertia[k], d)
            })
            .collect();
        axes.sort_by(|a, b| a.0.total_cmp(&b.0));
        let l = self.bounding_radius();
        let mut left = l * l;
        let mut lever2_over_i = 0.0;
        for (ik, d) in axes {
            let v2 = (d * d).min(left);
            lever2_over_i += v2 / ik;
            left -= v2;
        }
        1.0 / (1.0 / self.mass + lever2_over_i)
    }

    /// Largest distance from the centre of mass to a member's surface, m.
    pub fn bounding_radius(&self) -> f64 {
        use dem_core::VecOps;
        self.body_offsets
            .iter()
            .zip(&self.radii)
            .map(|(b, r)| b.length() + r)
            .fold(0.0, f64::max)
    }
}
