//! The paper's bulk materials, as the laboratory and industrial programs use them: corn (2D,
//! Coetzee & Els 2009 Table 1) and gravel (3D, Table 3), with their measured macro properties
//! (the calibration targets) and the calibrated micro parameters (the starting point).
//!
//! Where our copy of the paper has lost a number, the value chosen is marked as such.

/// What a material is calibrated against: a measured macro property.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Target {
    /// Metric name in `report.json` (CONTRACT.md units suffix).
    pub metric: &'static str,
    /// Measured value, in the metric's unit.
    pub value: f64,
    /// Where the number comes from.
    pub source: &'static str,
}

/// A bulk material: micro parameters of its particles and the macro targets it was calibrated
/// to. SI units; friction angles in degrees.
#[derive(Clone, Debug, PartialEq)]
pub struct BulkMaterial {
    /// `corn` or `gravel`.
    pub name: &'static str,
    /// 2 (corn: discs with an out-of-plane depth) or 3 (gravel: spheres).
    pub dim: usize,
    /// Particle (solid) density, kg/m^3.
    pub particle_density: f64,
    /// PFC's particle normal stiffness k_n, N/m: two grains in series make a contact of k_n / 2,
    /// a grain against a rigid wall a contact of k_n (the convention of every lab program).
    pub normal_stiffness: f64,
    /// PFC's particle shear stiffness k_s, N/m, combined as k_n (the paper takes k_s = k_n).
    pub shear_stiffness: f64,
    /// Particle-particle Coulomb friction coefficient.
    pub friction: f64,
    /// Particle-steel wall friction coefficient (initial value: tan of the measured angle,
    /// refined by `calibrate`).
    pub steel_friction: f64,
    /// Particle-glass wall friction coefficient (initial value as `steel_friction`).
    pub glass_friction: f64,
    /// PFC local damping factor. The paper used local damping throughout (section 2) and not
    /// its value; 0.7 is PFC's default, and is used here.
    pub local_damping: f64,
    /// Out-of-plane depth of the 2D discs for mass, m (1 m: per metre of depth; programs with
    /// a physical depth, like the silo's 730 mm, set their own). Unused in 3D.
    pub depth: f64,
    /// The measured macro properties.
    pub targets: Vec<Target>,
}

const TABLE1: &str = "Coetzee & Els 2009, Table 1, measured";

impl BulkMaterial {
    /// Corn (2D), Table 1: particle density 855 kg/m^3, k_n = k_s = 450 kN/m, particle
    /// friction 0.12 (calibrated); targets: bulk density 778 kg/m^3, internal friction 23 deg,
    /// angle of repose 25 deg, confined modulus 1.60 MPa, steel friction 14.9 deg, glass
    /// friction 12 deg (measured).
    pub fn corn() -> Self {
        Self {
            name: "corn",
            dim: 2,
            particle_density: 855.0,
            normal_stiffness: 450e3,
            shear_stiffness: 450e3,
            friction: 0.12,
            steel_friction: 14.9f64.to_radians().tan(),
            glass_friction: 12f64.to_radians().tan(),
            local_damping: 0.7,
            depth: 1.0,
            targets: vec![
                Target {
                    metric: "bulk_density_kg_per_m3",
                    value: 778.0,
                    source: TABLE1,
                },
                Target {
                    metric: "particle_density_kg_per_m3",
                    value: 855.0,
                    source: "Coetzee & Els 2009, Table 1, calibrated",
                },
                Target {
                    metric: "internal_friction_angle_deg",
                    value: 23.0,
                    source: TABLE1,
                },
                Target {
                    metric: "angle_of_repose_deg",
                    value: 25.0,
                    source: TABLE1,
                },
                Target {
                    metric: "confined_modulus_pa",
                    value: 1.60e6,
                    source: TABLE1,
                },
                Target {
                    metric: "steel_friction_angle_deg",
                    value: 14.9,
                    source: TABLE1,
                },
                Target {
                    metric: "glass_friction_angle_deg",
                    value: 12.0,
                    source: TABLE1,
                },
            ],
        }
    }

    /// Gravel (3D), Table 3: particle density 1518 kg/m^3, friction 0.53, angle of repose
    /// 41 deg. The stiffness's exponent is lost in our copy ("1.75 10^? N/m"); 1.75e5 N/m is
    /// taken (the order of the corn's 4.5e5 N/m for grains of a few cm), to be refined by the
    /// oedometer calibration.
    pub fn gravel() -> Self {
        Self {
            name: "gravel",
            dim: 3,
            particle_density: 1518.0,
            normal_stiffness: 1.75e5,
            shear_stiffness: 1.75e5,
            friction: 0.53,
            steel_friction: 0.53,
            glass_friction: 0.53,
            local_damping: 0.7,
            depth: 1.0,
            targets: vec![Target {
                metric: "angle_of_repose_deg",
                value: 41.0,
                source: "Coetzee & Els 2009, Table 3",
            }],
        }
    }

    /// By name: `corn` or `gravel`.
    pub fn by_name(name: &str) -> Option<Self> {
        match name {
            "corn" => Some(Self::corn()),
            "gravel" => Some(Self::gravel()),
            _ => None,
        }
    }

    /// The target of metric `metric`, if the material has one.
    pub fn target(&self, metric: &str) -> Option<&Target> {
        self.targets.iter().find(|t| t.metric == metric)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_values() {
        let c = BulkMaterial::corn();
        assert_eq!(
            (c.dim, c.particle_density, c.normal_stiffness),
            (2, 855.0, 450e3)
        );
        assert_eq!(c.target("bulk_density_kg_per_m3").unwrap().value, 778.0);
        assert!((c.steel_friction - 0.266).abs() < 1e-3);
        assert_eq!(BulkMaterial::by_name("gravel").unwrap().dim, 3);
        assert!(BulkMaterial::by_name("sand").is_none());
    }
}
