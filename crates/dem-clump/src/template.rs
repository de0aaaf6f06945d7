//! [`ClumpTemplate`]: member balls in a template frame.

use crate::{ClumpDim, ClumpError, MassMethod, MassProperties};
use dem_core::{check_positive, check_vector, Dim, VecOps};
use serde::{Deserialize, Serialize};

/// A rigid clump of overlapping balls (spheres in 3D, discs in 2D): member centres `offsets`
/// (m, in the template's own frame, any origin) and radii (m). Members of one clump never
/// touch each other in a simulation; they may overlap to any extent.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(bound = "")]
pub struct ClumpTemplate<D: Dim> {
    name: String,
    offsets: Vec<D::Vector>,
    radii: Vec<f64>,
}

impl<D: ClumpDim> ClumpTemplate<D> {
    /// Validated: at least one member, as many radii as offsets, finite offsets, radii > 0.
    pub fn new(
        name: impl Into<String>,
        offsets: Vec<D::Vector>,
        radii: Vec<f64>,
    ) -> Result<Self, ClumpError> {
        let name = name.into();
        let bad = |reason: String| ClumpError::InvalidTemplate {
            name: name.clone(),
            reason,
        };
        if offsets.is_empty() {
            return Err(bad("no members".into()));
        }
        if offsets.len() != radii.len() {
            return Err(bad(format!(
                "{} offsets but {} radii",
                offsets.len(),
                radii.len()
            )));
        }
        for (o, r) in offsets.iter().zip(&radii) {
            check_vector("member offset", *o)?;
            check_positive("member radius", *r)?;
        }
        Ok(Self {
            name,
            offsets,
            radii,
        })
    }

    /// One ball of radius `radius` (m) at the origin.
    pub fn single(name: impl Into<String>, radius: f64) -> Result<Self, ClumpError> {
        Self::new(name, vec![D::Vector::ZERO], vec![radius])
    }

    /// The template's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Member centres in the template frame, m.
    pub fn offsets(&self) -> &[D::Vector] {
        &self.offsets
    }

    /// Member radii, m.
    pub fn radii(&self) -> &[f64] {
        &self.radii
    }

    /// Number of members.
    pub fn len(&self) -> usize {
        self.radii.len()
    }

    /// Always false (a template has at least one member); for clippy's `len` rule.
    pub fn is_empty(&self) -> bool {
        self.radii.is_empty()
    }

    /// Largest member radius, m.
    pub fn max_radius(&self) -> f64 {
        self.radii.iter().cloned().fold(0.0, f64::max)
    }

    /// The template scaled by `factor` (> 0) about its origin: offsets and radii times `factor`.
    pub fn scaled(&self, factor: f64) -> Result<Self, ClumpError> {
        check_positive("scale factor", factor)?;
        Ok(Self {
            name: self.name.clone(),
            offsets: self.offsets.iter().map(|o| *o * factor).collect(),
            radii: self.radii.iter().map(|r| r * factor).collect(),
        })
    }

    /// Mass properties for a solid of `density` (kg/m^3, > 0); `depth` (m, > 0) is the
    /// out-of-plane depth of 2D discs (ignored in 3D). See [`MassMethod`] for the union and
    /// the sum-of-members options.
    pub fn mass_properties(
        &self,
        density: f64,
        depth: f64,
        method: MassMethod,
    ) -> Result<MassProperties<D>, ClumpError> {
        MassProperties::compute(self, density, depth, method)
    }
}
