//! Materials and the properties of material pairs.

use crate::validate::{check_non_negative, check_poisson, check_positive, check_range};
use crate::CoreError;
use serde::{Deserialize, Serialize};

/// Index of a material in a [`MaterialTable`].
#[derive(
    Copy, Clone, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize,
)]
pub struct MaterialId(pub u16);

/// One material: a particle material or a wall material (steel, glass).
///
/// Which fields matter depends on the contact law: the linear law reads `normal_stiffness` and
/// `shear_stiffness` (PFC particle stiffnesses, combined in series per contact), Hertz-Mindlin
/// reads `youngs_modulus` and `poisson_ratio`. Friction, restitution and rolling friction are
/// defaults that a [`MaterialTable`] pair entry may override.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Material {
    /// A name for reports.
    pub name: String,
    /// Particle (solid) density, kg/m^3. Walls ignore it.
    pub density: f64,
    /// Normal stiffness of this body, N/m (PFC `kn`). Default 1e5 N/m.
    pub normal_stiffness: f64,
    /// Shear stiffness of this body, N/m (PFC `ks`). Default = the normal stiffness, as the paper.
    pub shear_stiffness: f64,
    /// Young's modulus, Pa (Hertz-Mindlin). Default 1e7 Pa, a soft granular default.
    pub youngs_modulus: f64,
    /// Poisson's ratio, in (-1, 0.5) (Hertz-Mindlin). Default 0.3.
    pub poisson_ratio: f64,
    /// Coulomb friction coefficient, >= 0. Default 0.5.
    pub friction: f64,
    /// Normal coefficient of restitution, in (0, 1]. Default 1 (no viscous damping).
    pub restitution: f64,
    /// Rolling-friction coefficient (dimensionless, >= 0), used only by a rolling-resistance
    /// law. Default 0.
    pub rolling_friction: f64,
}

impl Material {
    /// A material of the given density (kg/m^3) with the defaults documented on each field.
    pub fn new(name: &str, density: f64) -> Result<Self, CoreError> {
        check_positive("density", density)?;
        Ok(Self {
            name: name.to_string(),
            density,
            normal_stiffness: 1e5,
            shear_stiffness: 1e5,
            youngs_modulus: 1e7,
            poisson_ratio: 0.3,
            friction: 0.5,
            restitution: 1.0,
            rolling_friction: 0.0,
        })
    }

    /// Sets the PFC particle stiffnesses kn, ks (N/m).
    pub fn with_stiffness(mut self, kn: f64, ks: f64) -> Result<Self, CoreError> {
        self.normal_stiffness = check_positive("normal_stiffness", kn)?;
        self.shear_stiffness = check_positive("shear_stiffness", ks)?;
        Ok(self)
    }

    /// Sets Young's modulus (Pa) and Poisson's ratio.
    pub fn with_elastic(mut self, youngs: f64, poisson: f64) -> Result<Self, CoreError> {
        self.youngs_modulus = check_positive("youngs_modulus", youngs)?;
        self.poisson_ratio = check_poisson(poisson)?;
        Ok(self)
    }

    /// Sets the friction coefficient (>= 0).
    pub fn with_friction(mut self, mu: f64) -> Result<Self, CoreError> {
        self.friction = check_non_negative("friction", mu)?;
        Ok(self)
    }

    /// Sets the normal coefficient of restitution, in (0, 1].
    pub fn with_restitution(mut self, e: f64) -> Result<Self, CoreError> {
        self.restitution = check_restitution(e)?;
        Ok(self)
    }

    /// Sets the rolling-friction coefficient (>= 0).
    pub fn with_rolling_friction(mut self, mu_r: f64) -> Result<Self, CoreError> {
        self.rolling_friction = check_non_negative("rolling_friction", mu_r)?;
        Ok(self)
    }

    /// Re-checks every field (for materials built by struct literal or deserialised).
    pub fn validate(&self) -> Result<(), CoreError> {
        check_positive("density", self.density)?;
        check_positive("normal_stiffness", self.normal_stiffness)?;
        check_positive("shear_stiffness", self.shear_stiffness)?;
        check_positive("youngs_modulus", self.youngs_modulus)?;
        check_poisson(self.poisson_ratio)?;
        check_non_negative("friction", self.friction)?;
        check_restitution(self.restitution)?;
        check_non_negative("rolling_friction", self.rolling_friction)?;
        Ok(())
    }
}

fn check_restitution(e: f64) -> Result<f64, CoreError> {
    check_range("restitution", e, 0.0, false, 1.0, true, "must be in (0, 1]")
}

/// The properties of one pair of materials that are not a simple combination of the two
/// materials' own: friction, restitution and rolling friction of the pair.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PairProperties {
    /// Coulomb friction coefficient of the pair, >= 0.
    pub friction: f64,
    /// Normal coefficient of restitution of the pair, in (0, 1].
    pub restitution: f64,
    /// Rolling-friction coefficient of the pair, >= 0.
    pub rolling_friction: f64,
}

impl PairProperties {
    /// Validated pair properties.
    pub fn new(friction: f64, restitution: f64, rolling_friction: f64) -> Result<Self, CoreError> {
        Ok(Self {
            friction: check_non_negative("friction", friction)?,
            restitution: check_restitution(restitution)?,
            rolling_friction: check_non_negative("rolling_friction", rolling_friction)?,
        })
    }
}

/// All materials of a scene and the properties of every pair.
///
/// Pair properties default to the smaller of the two materials' values (PFC's rule for friction:
/// the weaker surface governs); [`MaterialTable::set_pair`] overrides a pair, as the paper's
/// measured corn-steel (14.9 deg) and corn-glass (12 deg) wall frictions need.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MaterialTable {
    materials: Vec<Material>,
    /// Row-major `n x n`, symmetric.
    pairs: Vec<PairProperties>,
}

impl MaterialTable {
    /// An empty table.
    pub fn new() -> Self {
        Self::default()
    }

    /// Adds a material and returns its id. Pairs with the existing materials get the default
    /// combination.
    pub fn add(&mut self, m: Material) -> Result<MaterialId, CoreError> {
        m.validate()?;
        if self.materials.len() >= u16::MAX as usize {
            return Err(CoreError::TooManyMaterials {
                max: u16::MAX as usize,
            });
        }
        let n_old = self.materials.len();
        self.materials.push(m);
        let n = n_old + 1;
        let mut pairs = Vec::with_capacity(n * n);
        for i in 0..n {
            for j in 0..n {
                if i < n_old && j < n_old {
                    pairs.push(self.pairs[i * n_old + j]);
                } else {
                    pairs.push(Self::combine(&self.materials[i], &self.materials[j]));
                }
            }
        }
        self.pairs = pairs;
        Ok(MaterialId(n_old as u16))
    }

    fn combine(a: &Material, b: &Material) -> PairProperties {
        PairProperties {
            friction: a.friction.min(b.friction),
            restitution: a.restitution.min(b.restitution),
            rolling_friction: a.rolling_friction.min(b.rolling_friction),
        }
    }

    /// Overrides the properties of the pair (a, b) (and (b, a)).
    pub fn set_pair(
        &mut self,
        a: MaterialId,
        b: MaterialId,
        p: PairProperties,
    ) -> Result<(), CoreError> {
        self.get(a)?;
        self.get(b)?;
        PairProperties::new(p.friction, p.restitution, p.rolling_friction)?;
        let n = self.materials.len();
        self.pairs[a.0 as usize * n + b.0 as usize] = p;
        self.pairs[b.0 as usize * n + a.0 as usize] = p;
        Ok(())
    }

    /// The material with id `id`.
    pub fn get(&self, id: MaterialId) -> Result<&Material, CoreError> {
        self.materials
            .get(id.0 as usize)
            .ok_or(CoreError::UnknownMaterial {
                id: id.0,
                count: self.materials.len(),
            })
    }

    /// The pair properties of (a, b); both ids must be valid (checked when particles are added).
    #[inline]
    pub fn pair(&self, a: MaterialId, b: MaterialId) -> &PairProperties {
        &self.pairs[a.0 as usize * self.materials.len() + b.0 as usize]
    }

    /// Number of materials.
    pub fn len(&self) -> usize {
        self.materials.len()
    }

    /// True when the table holds no material.
    pub fn is_empty(&self) -> bool {
        self.materials.is_empty()
    }

    /// All materials, by id.
    pub fn materials(&self) -> &[Material] {
        &self.materials
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pair_defaults_and_overrides() {
        let mut t = MaterialTable::new();
        let corn = t
            .add(
                Material::new("corn", 855.0)
                    .unwrap()
                    .with_friction(0.4)
                    .unwrap(),
            )
            .unwrap();
        let steel = t
            .add(
                Material::new("steel", 7850.0)
                    .unwrap()
                    .with_friction(0.6)
                    .unwrap(),
            )
            .unwrap();
        assert_eq!(t.pair(corn, steel).friction, 0.4);
        let mu = 14.9f64.to_radians().tan();
        t.set_pair(corn, steel, PairProperties::new(mu, 1.0, 0.0).unwrap())
            .unwrap();
        assert_eq!(t.pair(steel, corn).friction, mu);
        assert_eq!(t.pair(corn, corn).friction, 0.4);
        // adding a third keeps the override
        let glass = t.add(Material::new("glass", 2500.0).unwrap()).unwrap();
        assert_eq!(t.pair(corn, steel).friction, mu);
        assert_eq!(t.pair(glass, corn).friction, 0.4);
        assert!(t.get(MaterialId(7)).is_err());
    }

    #[test]
    fn bad_material_fields_are_named() {
        assert!(Material::new("x", 0.0)
            .unwrap_err()
            .to_string()
            .contains("density = 0"));
        let m = Material::new("x", 1.0).unwrap();
        assert!(m
            .clone()
            .with_stiffness(-1.0, 1.0)
            .unwrap_err()
            .to_string()
            .contains("normal_stiffness"));
        assert!(m
            .clone()
            .with_elastic(1e7, 0.5)
            .unwrap_err()
            .to_string()
            .contains("poisson_ratio = 0.5"));
        assert!(m.clone().with_elastic(1e7, -1.0).is_err());
        assert!(m
            .clone()
            .with_friction(-0.1)
            .unwrap_err()
            .to_string()
            .contains("friction = -0.1"));
        assert!(m
            .clone()
            .with_restitution(0.0)
            .unwrap_err()
            .to_string()
            .contains("restitution = 0"));
        assert!(m.clone().with_restitution(1.01).is_err());
        assert!(m.with_rolling_friction(f64::NAN).is_err());
    }
}
