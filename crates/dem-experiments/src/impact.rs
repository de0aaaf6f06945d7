//! The `impact` experiment of `CONTRACT.md`: one collision of a particle with a fixed rigid wall, or with a
//! second identical free particle. No gravity, no local damping.
//!
//! The example `examples/impact.rs` is a thin `main` over [`run_impact`]; the scene lives here so that tests call
//! it directly (examples have no `CARGO_BIN_EXE_*`).
//!
//! ## Model
//! - `--model linear`: [`LinearSpringDashpot`], the contact stiffness *is* `--kn`/`--ks` (the `k` in
//!   `F = k d`, [`LinearParams::direct`], set with `set_pair_params` / `set_wall_params`; the wall is rigid).
//! - `--model hertz`: [`HertzMindlin`] from the particles' `--youngs`, `--poisson`; the wall is rigid
//!   ([`Wall::rigid`]: only the particle's elastic term). In 2D the library applies the point-contact Hertz law to
//!   the disc radii (see [`HertzMindlin`]); the disc's `--depth` sets its mass and inertia.
//! - Damping from `--restitution` with the same critical damping ratio in shear as in normal
//!   ([`DashpotSpec::Restitution`]; Hertz: the Tsuji form of LIGGGHTS), Coulomb cap on the whole normal force
//!   ([`dem::dem_contact::CoulombCap::Total`]), `--allow-tension` lets the normal dashpot pull.
//!
//! ## Frame
//! 3D: the wall is the plane z = 0 with normal +z, the particle starts just out of contact above it (a gap of
//! half a step of approach) with velocity (t, 0, -n); 2D: wall y = 0, velocity (t, -n). `particle`: the first
//! particle moves with (t, 0, +n) towards the second above it, which moves with (-t, 0, -n). Spins are
//! counter-clockwise positive.
//!
//! ## Time step
//! Without `--dt`: the contact duration of the closed forms divided by the fidelity's resolution (100, 200 or
//! 1000 steps per contact), at most a tenth of the stable limit. The stable limit is the contract's: linear
//! `2 sqrt(m*/k)` with `k` the stiffer of kn and ks; Hertz the same with the tangent stiffness at the closed-form
//! peak overlap of the undamped impact (which bounds the damped one). The World computes its own limit; the scene
//! sets `WorldConfig::expected_overlap_fraction` to that peak overlap over `R*` so the two agree, and checks they
//! do. A larger `--dt` is refused (exit 1) naming both numbers.
//!
//! ## Measurement
//! Every metric is read from the run: the normal force of the contact is the particle's total force along the
//! normal (no gravity, no damping, one contact: the force on the particle is the contact force), and a step counts
//! towards `contact_duration_s` when the contact is touching and that force is non-zero (tensile with
//! `--allow-tension`; with the clamp a receding contact may still overlap with exactly zero force).
//!
//! ## Checkpoints
//! `--checkpoint-every S` writes, every S s of simulated time, the World's state and the collision loop's
//! (the time series so far, the contact counters and maxima) through the harness
//! ([`Experiment::save_checkpoint`]); `--resume FILE` builds the same initial scene (which gives the "before"
//! values), restores the checkpoint's state and continues: the same bits as the uninterrupted run. A
//! checkpoint of other inputs is refused (exit 2).

use crate::cli::CommonArgs;
use crate::error::{ExperimentError, Result, ResultExt};
use crate::experiment::Experiment;
use crate::fidelity::Fidelity;
use crate::output::LinePlot;
use crate::report::Report;
use crate::validate::{in_range_open, in_range_open_closed, spin_vector};
use crate::validate::{parse_finite, parse_non_negative, parse_positive};
use dem::dem_contact::{
    damping_ratio_from_restitution, effective_youngs_modulus, hertz_contact_duration,
    hertz_max_force, hertz_max_overlap, linear_contact_duration, linear_max_overlap, ContactLaw,
    DashpotSpec, HertzMindlin, LinearParams, LinearSpringDashpot,
};
use dem::dem_walls::{Wall, WallShape};
use dem::{World, WorldConfig};
use dem_core::{Dim, Material, MaterialId, MaterialTable, PairProperties, VecOps, D2, D3};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Name of the experiment, as in `report.json`.
pub const NAME: &str = "impact";

/// Steps in contact after which the particle is taken as separated and the run stops.
const STEPS_AFTER_SEPARATION: u32 = 5;

/// What the particle hits.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Target {
    /// The fixed rigid plane z = 0 (2D: y = 0).
    Wall,
    /// A second identical free particle.
    Particle,
}

/// Contact law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Model {
    /// Linear spring-dashpot with the contact stiffness given directly.
    Linear,
    /// Hertz-Mindlin from Young's modulus and Poisson's ratio.
    Hertz,
}

impl Model {
    fn as_str(self) -> &'static str {
        match self {
            Model::Linear => "linear",
            Model::Hertz => "hertz",
        }
    }
}

impl Target {
    fn as_str(self) -> &'static str {
        match self {
            Target::Wall => "wall",
            Target::Particle => "particle",
        }
    }
}

/// The flags of `impact` (CONTRACT.md), with the common ones flattened in.
#[derive(Debug, Clone, clap::Parser)]
#[command(
    name = "impact",
    version,
    about = "One collision: a particle hits a rigid wall or an identical particle",
    after_help = "Checkpoints: --checkpoint-every S saves the collision every S s of simulated time; --resume FILE continues it with the same bits."
)]
pub struct ImpactCli {
    /// The flags every program takes.
    #[command(flatten)]
    pub common: CommonArgs,
    /// What the particle hits.
    #[arg(long, value_enum, default_value_t = Target::Wall)]
    pub target: Target,
    /// Particle radius, m.
    #[arg(long, value_name = "M", default_value_t = 0.01, value_parser = parse_positive)]
    pub radius: f64,
    /// Particle density, kg/m^3.
    #[arg(long, value_name = "KG_PER_M3", default_value_t = 2500.0, value_parser = parse_positive)]
    pub density: f64,
    /// Contact law.
    #[arg(long, value_enum, default_value_t = Model::Linear)]
    pub model: Model,
    /// Linear: normal stiffness of this contact (the k in F = k overlap), N/m.
    #[arg(long, value_name = "N_PER_M", default_value_t = 1e5, value_parser = parse_positive)]
    pub kn: f64,
    /// Linear: tangential stiffness of this contact, N/m [default: = kn].
    #[arg(long, value_name = "N_PER_M", value_parser = parse_positive)]
    pub ks: Option<f64>,
    /// Hertz: the particles' Young's modulus, Pa (the wall is rigid).
    #[arg(long, value_name = "PA", default_value_t = 1e7, value_parser = parse_positive)]
    pub youngs: f64,
    /// Hertz: the particles' Poisson's ratio, in (-1, 0.5).
    #[arg(long, value_name = "NU", default_value_t = 0.3, value_parser = parse_finite)]
    pub poisson: f64,
    /// Normal coefficient of restitution, 0 < E <= 1; sets the damping (same ratio in shear).
    #[arg(long, value_name = "E", default_value_t = 1.0, value_parser = parse_finite)]
    pub restitution: f64,
    /// Coulomb friction coefficient, >= 0.
    #[arg(long, value_name = "MU", default_value_t = 0.0, value_parser = parse_non_negative)]
    pub friction: f64,
    /// Approach speed along the contact normal, m/s, > 0 (for `particle`, each particle's).
    #[arg(long, value_name = "M_PER_S", default_value_t = 1.0, value_parser = parse_positive)]
    pub normal_speed: f64,
    /// Speed along the tangent (+x) at the start, m/s (for `particle`, each particle's, opposite senses).
    #[arg(long, value_name = "M_PER_S", default_value_t = 0.0, value_parser = parse_finite)]
    pub tangential_speed: f64,
    /// The particle's initial angular velocity, rad/s: `wx,wy,wz` in 3D, one number in 2D (`0` is zero in both).
    #[arg(
        long,
        value_name = "W",
        default_value = "0",
        allow_hyphen_values = true
    )]
    pub spin: String,
    /// The second particle's initial angular velocity, for `particle` (as `--spin`).
    #[arg(
        long,
        value_name = "W",
        default_value = "0",
        allow_hyphen_values = true
    )]
    pub target_spin: String,
    /// Let the normal dashpot pull (attractive force); without it the normal force is clamped at zero.
    #[arg(long)]
    pub allow_tension: bool,
    /// 2D: the discs' out-of-plane depth, m (mass, inertia).
    #[arg(long, value_name = "M", default_value_t = 1.0, value_parser = parse_positive)]
    pub depth: f64,
    /// Time step, s [default: from the contact duration].
    #[arg(long, value_name = "S", value_parser = parse_positive)]
    pub dt: Option<f64>,
}

/// The inputs of one run, each checked on its own: everything that determines the run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ImpactConfig {
    /// 2 or 3.
    pub dim: u8,
    /// What the particle hits.
    pub target: Target,
    /// Contact law.
    pub model: Model,
    /// Radius, m.
    pub radius: f64,
    /// Density, kg/m^3.
    pub density: f64,
    /// Linear normal contact stiffness, N/m.
    pub kn: f64,
    /// Linear tangential contact stiffness, N/m.
    pub ks: f64,
    /// Hertz: Young's modulus, Pa.
    pub youngs: f64,
    /// Hertz: Poisson's ratio.
    pub poisson: f64,
    /// Normal coefficient of restitution.
    pub restitution: f64,
    /// Coulomb friction coefficient.
    pub friction: f64,
    /// Approach speed along the normal, m/s.
    pub normal_speed: f64,
    /// Tangential speed at the start, m/s.
    pub tangential_speed: f64,
    /// Initial spin of the first particle, rad/s (2D: only `[0]`, about +z).
    pub spin: [f64; 3],
    /// Initial spin of the second particle, rad/s.
    pub target_spin: [f64; 3],
    /// Let the normal force be tensile.
    pub allow_tension: bool,
    /// 2D disc depth, m.
    pub depth: f64,
    /// `--dt`, s, if given.
    pub dt: Option<f64>,
    /// Without `--dt`: steps per closed-form contact duration (from `--fidelity`).
    pub steps_per_contact: u32,
}

fn parse_spin(flag: &str, s: &str, dim: u8) -> Result<[f64; 3]> {
    let mut out = [0.0; 3];
    // The contract's default `--spin 0` is one number in either dimension.
    if dim == 3 && s.trim().parse::<f64>() == Ok(0.0) {
        return Ok(out);
    }
    let v = spin_vector(flag, s, dim)?;
    out[..v.len()].copy_from_slice(&v);
    Ok(out)
}

impl ImpactCli {
    /// Checks every value on its own ([`ExperimentError::BadFlag`], exit status 2, naming the flag and the value)
    /// and resolves the defaults that depend on other flags (`--ks` = kn, the spin length by `--dim`).
    pub fn config(&self) -> Result<ImpactConfig> {
        let dim = self.common.dim_among(3, &[2, 3])?;
        let poisson = in_range_open("--poisson", self.poisson, -1.0, 0.5)?;
        let restitution = in_range_open_closed("--restitution", self.restitution, 0.0, 1.0)?;
        Ok(ImpactConfig {
            dim,
            target: self.target,
            model: self.model,
            radius: crate::validate::positive("--radius", self.radius)?,
            density: crate::validate::positive("--density", self.density)?,
            kn: crate::validate::positive("--kn", self.kn)?,
            ks: crate::validate::positive("--ks", self.ks.unwrap_or(self.kn))?,
            youngs: crate::validate::positive("--youngs", self.youngs)?,
            poisson,
            restitution,
            friction: crate::validate::non_negative("--friction", self.friction)?,
            normal_speed: crate::validate::positive("--normal-speed", self.normal_speed)?,
            tangential_speed: crate::validate::finite("--tangential-speed", self.tangential_speed)?,
            spin: parse_spin("--spin", &self.spin, dim)?,
            target_spin: parse_spin("--target-spin", &self.target_spin, dim)?,
            allow_tension: self.allow_tension,
            depth: crate::validate::positive("--depth", self.depth)?,
            dt: self
                .dt
                .map(|dt| crate::validate::positive("--dt", dt))
                .transpose()?,
            steps_per_contact: steps_per_contact(self.common.fidelity),
        })
    }
}

/// Steps per closed-form contact duration when `--dt` is not given.
pub fn steps_per_contact(f: Fidelity) -> u32 {
    f.choose(100, 200, 1000)
}

/// The state of the collision loop: what a checkpoint holds beside the world.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
struct Collision {
    /// Rows of `time_series.csv` so far.
    rows: Vec<Vec<f64>>,
    /// Steps with a non-zero normal force.
    contact_steps: u64,
    /// Largest overlap, m, and normal force, N, so far.
    max_overlap: f64,
    max_force: f64,
    /// Whether the contact has begun, and the steps since it ended.
    started: bool,
    apart: u32,
}

/// The analytic side of the scene: effective quantities, the closed-form time scale, the expected peak overlap
/// and the references the measured metrics are compared with.
#[derive(Debug, Clone)]
struct Analytic {
    /// Particle mass, kg.
    mass: f64,
    /// Effective mass of the contact, kg.
    m_eff: f64,
    /// Effective radius of the contact, m.
    r_eff: f64,
    /// Normal approach speed of the contact, m/s (2n for two particles).
    v_rel: f64,
    /// Critical damping ratio (linear: of the dashpot; Hertz: the Tsuji ratio before the sqrt(5/6) factor).
    beta: f64,
    /// Contact duration of the closed form (the time scale of the default step), s.
    duration: f64,
    /// Peak overlap the stable step is taken at, m.
    expected_overlap: f64,
    /// Effective Young's modulus (Hertz), Pa.
    e_star: f64,
    /// (metric, value, source).
    refs: Vec<(&'static str, f64, String)>,
}

/// The linear spring-dashpot contact with the normal force clamped at zero (no tension), starting at zero
/// overlap with approach speed v: returns `(omega_d t_F, e)`, the phase at which the force ends and the
/// restitution.
///
/// Until the force first reaches zero the clamp is inactive, so the motion is the tension-allowed one,
/// `x = (v / w_d) exp(-beta w0 t) sin(w_d t)`. The force `k x + c x'` (`c = 2 beta w0 m*`) vanishes where
/// `w0^2 (1 - 2 beta^2) sin(w_d t) + 2 beta w0 w_d cos(w_d t) = 0`, i.e. at
/// `w_d t_F = pi - atan2(2 beta sqrt(1 - beta^2), 1 - 2 beta^2)`. After it the particle moves freely
/// (`d/dt (k x + c x') = k x' < 0` keeps the force at zero), so
/// `e = -x'(t_F) / v = -exp(-beta w0 t_F) (cos(w_d t_F) - beta / sqrt(1 - beta^2) sin(w_d t_F))`.
/// For beta = 0 this is half a period and e = 1.
fn clamped_linear(beta: f64) -> (f64, f64) {
    let s = (1.0 - beta * beta).sqrt();
    let phase = PI - (2.0 * beta * s).atan2(1.0 - 2.0 * beta * beta);
    // beta w0 t_F = beta phase / sqrt(1 - beta^2)
    let e = -(-beta * phase / s).exp() * (phase.cos() - beta / s * phase.sin());
    (phase, e)
}

fn analytic(cfg: &ImpactConfig, volume: f64) -> Analytic {
    let mass = cfg.density * volume;
    let pair = cfg.target == Target::Particle;
    let (m_eff, r_eff, v_rel) = if pair {
        (0.5 * mass, 0.5 * cfg.radius, 2.0 * cfg.normal_speed)
    } else {
        (mass, cfg.radius, cfg.normal_speed)
    };
    let beta = damping_ratio_from_restitution(cfg.restitution);
    let e = cfg.restitution;
    let mut refs = Vec::new();
    let elastic_nu = (cfg.youngs, cfg.poisson);
    let e_star = effective_youngs_modulus(elastic_nu, pair.then_some(elastic_nu));
    let (duration, expected_overlap) = match cfg.model {
        Model::Linear => {
            let t_c = linear_contact_duration(m_eff, cfg.kn, beta);
            let d_max = linear_max_overlap(m_eff, cfg.kn, beta, v_rel);
            // The library's closed forms (linear_restitution, linear_contact_duration) are those of the
            // tension-allowed contact. With the clamp (the default, no --allow-tension) and e < 1 the dashpot
            // would pull at the end of the contact, the clamp removes that pull, the force ends earlier and the
            // rebound is faster: the requested e does not hold then. The clamped contact has its own closed form
            // (`clamped_linear`); with e = 1 there is no dashpot and the two coincide.
            if cfg.allow_tension || e == 1.0 {
                refs.push((
                    "restitution_normal",
                    e,
                    "analytic: linear spring-dashpot with tension, e = exp(-beta pi / sqrt(1 - beta^2)), the requested restitution".to_string(),
                ));
                refs.push((
                    "contact_duration_s",
                    t_c,
                    "analytic: linear spring-dashpot, half a damped period pi / (w0 sqrt(1 - beta^2)) (dem_contact::linear_contact_duration)".to_string(),
                ));
            } else {
                let (phase, e_clamped) = clamped_linear(beta);
                let w_d = (cfg.kn / m_eff).sqrt() * (1.0 - beta * beta).sqrt();
                refs.push((
                    "restitution_normal",
                    e_clamped,
                    format!("analytic: linear spring-dashpot, normal force clamped at zero (no tension), beta = {beta:.6}; the requested e = {e} holds only with tension"),
                ));
                refs.push((
                    "contact_duration_s",
                    phase / w_d,
                    "analytic: linear spring-dashpot, normal force clamped at zero: force ends at w_d t = pi - atan2(2 beta sqrt(1 - beta^2), 1 - 2 beta^2)".to_string(),
                ));
            }
            // The peak overlap comes before the force could turn tensile, so it holds with or without the clamp.
            refs.push((
                "max_overlap_m",
                d_max,
                "analytic: linear spring-dashpot, (v / w0) exp(-beta arccos(beta) / sqrt(1 - beta^2)) (dem_contact::linear_max_overlap)".to_string(),
            ));
            if e == 1.0 {
                refs.push((
                    "max_normal_force_n",
                    cfg.kn * d_max,
                    "analytic: undamped linear spring, kn v sqrt(m*/kn)".to_string(),
                ));
            }
            (t_c, d_max)
        }
        Model::Hertz => {
            let t_c = hertz_contact_duration(m_eff, r_eff, e_star, v_rel);
            let d_max = hertz_max_overlap(m_eff, r_eff, e_star, v_rel);
            if e == 1.0 {
                let src = |what: &str| {
                    format!("analytic: elastic Hertz impact, {what} (Johnson 1985, Sec. 11.4)")
                };
                refs.push(("restitution_normal", 1.0, src("no dissipation")));
                refs.push((
                    "contact_duration_s",
                    t_c,
                    src("2.868 (m*^2 / (R* E*^2 v))^(1/5)"),
                ));
                refs.push((
                    "max_overlap_m",
                    d_max,
                    src("(15 m* v^2 / (16 E* sqrt(R*)))^(2/5)"),
                ));
                refs.push((
                    "max_normal_force_n",
                    hertz_max_force(m_eff, r_eff, e_star, v_rel),
                    src("4/3 E* sqrt(R*) d_max^(3/2)"),
                ));
            }
            // The undamped contact has the largest overlap, so its stiffness bounds the damped one's.
            (t_c, d_max)
        }
    };
    Analytic {
        mass,
        m_eff,
        r_eff,
        v_rel,
        beta,
        duration,
        expected_overlap,
        e_star,
        refs,
    }
}

/// The analytic restitution of the normal motion where one is known (for the sliding reference).
fn known_restitution(a: &Analytic) -> Option<f64> {
    a.refs
        .iter()
        .find(|r| r.0 == "restitution_normal")
        .map(|r| r.1)
}

/// How the law of a run is set up.
struct Setup<D: Dim, L: ContactLaw<D>> {
    law: L,
    materials: MaterialTable,
    particle: MaterialId,
    wall: MaterialId,
    /// Parameters of the particle-particle contact, replacing what the law derives from the materials.
    pair_params: Option<L::Params>,
    /// Parameters of the particle-wall contact, likewise.
    wall_params: Option<L::Params>,
    /// Parameters of the contact that takes place, for the stable limit.
    contact_params: L::Params,
}

fn materials(cfg: &ImpactConfig) -> Result<(MaterialTable, MaterialId, MaterialId)> {
    let mut t = MaterialTable::new();
    let bad = |e: dem_core::CoreError| ExperimentError::run_failed(format!("material: {e}"));
    let m = Material::new("particle", cfg.density)
        .and_then(|m| m.with_elastic(cfg.youngs, cfg.poisson))
        .and_then(|m| m.with_stiffness(cfg.kn, cfg.ks))
        .and_then(|m| m.with_friction(cfg.friction))
        .and_then(|m| m.with_restitution(cfg.restitution))
        .map_err(bad)?;
    // The wall's own elastic properties are never used: the wall is rigid.
    let w = Material {
        name: "rigid wall".into(),
        ..m.clone()
    };
    let p = t.add(m).map_err(bad)?;
    let wall = t.add(w).map_err(bad)?;
    let props = PairProperties::new(cfg.friction, cfg.restitution, 0.0).map_err(bad)?;
    for (a, b) in [(p, p), (p, wall), (wall, wall)] {
        t.set_pair(a, b, props).map_err(bad)?;
    }
    Ok((t, p, wall))
}

fn linear_setup<D: Dim>(cfg: &ImpactConfig) -> Result<Setup<D, LinearSpringDashpot>> {
    let (materials, particle, wall) = materials(cfg)?;
    let direct = LinearParams::direct(
        cfg.kn,
        cfg.ks,
        cfg.friction,
        DashpotSpec::Restitution(cfg.restitution),
    )
    .run_failed("linear contact parameters")?
    .with_tension(cfg.allow_tension);
    let law = LinearSpringDashpot::new().with_tension(cfg.allow_tension);
    let (pair_params, wall_params) = match cfg.target {
        Target::Particle => (Some(direct), None),
        // a lone particle has no self pair in the World's stable limit: only the wall contact counts
        Target::Wall => (None, Some(direct)),
    };
    Ok(Setup {
        law,
        materials,
        particle,
        wall,
        pair_params,
        wall_params,
        contact_params: direct,
    })
}

fn hertz_setup<D: Dim>(cfg: &ImpactConfig) -> Result<Setup<D, HertzMindlin>> {
    let (materials, particle, wall) = materials(cfg)?;
    // Dashpots from the pair's restitution (the Tsuji form, same ratio in shear), total cap.
    let law = HertzMindlin::new().with_tension(cfg.allow_tension);
    let m = materials.get(particle).run_failed("material")?;
    let props = materials.pair(particle, wall);
    let other = match cfg.target {
        Target::Wall => None,
        Target::Particle => Some(m),
    };
    let contact_params = ContactLaw::<D>::pair_params(&law, m, other, props)
        .run_failed("Hertz contact parameters")?;
    // The self pair of a single particle (wall target) has half the effective radius and half the mass of the
    // wall contact and half its E*: its limit is 2 sqrt(2) times the wall contact's, so it never sets the World's.
    Ok(Setup {
        law,
        materials,
        particle,
        wall,
        pair_params: None,
        wall_params: None,
        contact_params,
    })
}

/// Runs the `impact` experiment: validates the flags (exit 2), sets up and runs the collision, writes
/// `time_series.csv` and `normal_force.png`, and returns the report.
pub fn run_impact(exp: &mut Experiment, cli: &ImpactCli) -> Result<Report> {
    run_impact_with(exp, cli, &mut |_| false)
}

/// A fault injected by a test, to see what a failed run keeps: called before every step with the
/// world's step count; where it returns true, the first particle's velocity is made NaN.
pub type ImpactFault<'a> = &'a mut dyn FnMut(u64) -> bool;

/// [`run_impact`] with `fault` asked before every step. A run that fails (non-finite state, no
/// separation) writes `time_series.csv` with the rows so far (listed in the failed run's report).
pub fn run_impact_with(
    exp: &mut Experiment,
    cli: &ImpactCli,
    fault: ImpactFault,
) -> Result<Report> {
    let cfg = cli.config()?;
    match (cfg.dim, cfg.model) {
        (2, Model::Linear) => simulate::<D2, _>(exp, &cfg, linear_setup(&cfg)?, fault),
        (2, Model::Hertz) => simulate::<D2, _>(exp, &cfg, hertz_setup(&cfg)?, fault),
        (_, Model::Linear) => simulate::<D3, _>(exp, &cfg, linear_setup(&cfg)?, fault),
        (_, Model::Hertz) => simulate::<D3, _>(exp, &cfg, hertz_setup(&cfg)?, fault),
    }
}

fn ang<D: Dim>(w: &[f64; 3]) -> D::AngVector {
    let n = D::AngVector::COMPONENTS;
    // In 2D the one component is the spin about +z, given as the only number.
    D::AngVector::from_components(&w[..n]).expect("length matches by construction")
}

fn spin_metric<D: Dim>(report: &mut Report, name: &str, w: D::AngVector) {
    if D::AngVector::COMPONENTS == 1 {
        report.metric(name, w.get(0));
    } else {
        report.metric_array(name, &w.to_vec());
    }
}

fn spin_parameter<D: Dim>(report: &mut Report, name: &str, w: &[f64; 3]) {
    if D::AngVector::COMPONENTS == 1 {
        report.parameter(name, w[0]);
    } else {
        report.parameter(name, w.to_vec());
    }
}

fn index_of<D: Dim>(world: &World<D, impl ContactLaw<D>>, id: dem_core::ParticleId) -> usize {
    world
        .particles
        .id
        .iter()
        .position(|&i| i == id)
        .expect("particles are never removed")
}

fn simulate<D: Dim, L: ContactLaw<D>>(
    exp: &mut Experiment,
    cfg: &ImpactConfig,
    setup: Setup<D, L>,
    fault: ImpactFault,
) -> Result<Report> {
    let pair = cfg.target == Target::Particle;
    let a = analytic(cfg, D::ball_volume(cfg.radius, cfg.depth));
    let r = cfg.radius;

    // The contract's stable limit of this contact.
    let limit =
        setup
            .law
            .critical_time_step(&setup.contact_params, a.m_eff, a.r_eff, a.expected_overlap);
    if a.expected_overlap > 0.5 * r {
        return Err(ExperimentError::impossible(format!(
            "the expected peak overlap {:e} m is more than half the radius {r:e} m: the contact is too soft for an \
             approach speed of {} m/s",
            a.expected_overlap, a.v_rel
        )));
    }
    let (dt, dt_source) = match cfg.dt {
        Some(dt) => {
            if dt > limit {
                return Err(ExperimentError::impossible(format!(
                    "--dt {dt:e} s is above the stable limit {limit:e} s of this contact (2 sqrt(m*/k), m* = {:e} kg, \
                     k the stiffer of the normal and tangential stiffness{})",
                    a.m_eff,
                    if cfg.model == Model::Hertz {
                        format!(" at the expected peak overlap {:e} m", a.expected_overlap)
                    } else {
                        String::new()
                    }
                )));
            }
            (dt, "--dt".to_string())
        }
        None => {
            let by_duration = a.duration / f64::from(cfg.steps_per_contact);
            if by_duration <= 0.1 * limit {
                (
                    by_duration,
                    format!("contact duration / {}", cfg.steps_per_contact),
                )
            } else {
                (0.1 * limit, "0.1 x stable limit".to_string())
            }
        }
    };

    let config = WorldConfig::<D> {
        track_energy: true,
        local_damping: None,
        depth: cfg.depth,
        expected_overlap_fraction: (a.expected_overlap / a.r_eff).clamp(f64::MIN_POSITIVE, 1.0),
        ..WorldConfig::zero_gravity()
    };
    let Setup {
        law,
        materials,
        particle,
        wall,
        pair_params,
        wall_params,
        ..
    } = setup;
    let mut world = World::<D, L>::new(law, materials, config).run_failed("building the world")?;
    if let Some(p) = pair_params {
        world.set_pair_params(particle, particle, p);
    }
    if let Some(p) = wall_params {
        world.set_wall_params(particle, wall, p);
    }
    let up = D::up();
    let tangent = D::vector(1.0, 0.0, 0.0);
    let (vn, vt) = (cfg.normal_speed, cfg.tangential_speed);
    // Just out of contact: half a step of approach.
    let gap = 0.5 * a.v_rel * dt;
    let (i0, i1) = if pair {
        let i0 = world
            .add_ball(D::Vector::ZERO, tangent * vt + up * vn, r, particle)
            .run_failed("adding the particle")?;
        let i1 = world
            .add_ball(up * (2.0 * r + gap), tangent * -vt - up * vn, r, particle)
            .run_failed("adding the target particle")?;
        (i0, Some(i1))
    } else {
        world
            .add_wall(
                Wall::new(
                    WallShape::plane(D::Vector::ZERO, up).run_failed("wall")?,
                    wall,
                )
                .rigid(),
            )
            .run_failed("adding the wall")?;
        let i0 = world
            .add_ball(up * (r + gap), tangent * vt - up * vn, r, particle)
            .run_failed("adding the particle")?;
        (i0, None)
    };
    world.particles.omega[i0] = ang::<D>(&cfg.spin);
    if let Some(i1) = i1 {
        world.particles.omega[i1] = ang::<D>(&cfg.target_spin);
    }
    let id0 = world.particles.id[i0];
    let id1 = i1.map(|i| world.particles.id[i]);
    world.set_dt(dt).run_failed("time step")?;

    // The World's own limit must be the contract's for this scene.
    let (world_limit, reason) = world.stable_time_step().run_failed("stable time step")?;
    if (world_limit - limit).abs() > 1e-9 * limit {
        return Err(ExperimentError::run_failed(format!(
            "the World's stable limit {world_limit:e} s ({reason}) differs from this contact's {limit:e} s"
        )));
    }
    world.prepare().impossible("time step")?;

    let v_before = world.particles.velocity[i0];
    let w_before = world.particles.omega[i0];
    let v1_before = i1.map(|i| world.particles.velocity[i]);

    // Header of the time series.
    let axes = ["x", "y", "z"];
    let mut header: Vec<String> =
        vec!["time_s".into(), "overlap_m".into(), "normal_force_n".into()];
    let comps = D::Vector::COMPONENTS;
    let ang_comps = D::AngVector::COMPONENTS;
    let spin_names: Vec<String> = if ang_comps == 1 {
        vec!["w_rad_per_s".into()]
    } else {
        axes.iter().map(|a| format!("w{a}_rad_per_s")).collect()
    };
    header.extend(axes[..comps].iter().map(|a| format!("v{a}_m_per_s")));
    header.extend(spin_names.iter().cloned());
    if pair {
        header.extend(axes[..comps].iter().map(|a| format!("target_v{a}_m_per_s")));
        header.extend(spin_names.iter().map(|s| format!("target_{s}")));
    }

    let max_steps = (50.0 * a.duration / dt).ceil() as u64 + 1000;
    let progress = exp.progress(
        ((a.duration + 2.0 * gap / a.v_rel) / dt).ceil() as u64 + 10,
        "colliding",
    );
    // the initial state is built above either way (it gives the "before" values); a resumed run then takes
    // the checkpoint's state and the loop's
    let inputs = crate::experiment::run_inputs(exp.common(), cfg);
    let mut st = match exp.resume::<D, L::History, Collision>(&inputs)? {
        Some(r) => {
            world.restore(r.world).run_failed("--resume")?;
            r.protocol
        }
        None => Collision::default(),
    };
    let mut checkpoints = exp.checkpoint_schedule(0.0, world.time());
    loop {
        let Collision {
            rows,
            contact_steps,
            max_overlap,
            max_force,
            started,
            apart,
        } = &mut st;
        // Measure the current state (the forces are those at the current positions).
        let j0 = index_of(&world, id0);
        let j1 = id1.map(|id| index_of(&world, id));
        let p = &world.particles;
        let (overlap, normal_force, touching) = match j1 {
            None => (
                r - p.position[j0].dot(up),
                p.force[j0].dot(up),
                world.touching_wall_contacts() > 0,
            ),
            Some(j1) => {
                let d = p.position[j1] - p.position[j0];
                let dist = d.length();
                let n = d / dist;
                (
                    2.0 * r - dist,
                    -p.force[j0].dot(n),
                    world.touching_pairs() > 0,
                )
            }
        };
        let mut row = vec![
            world.time(),
            overlap.max(0.0),
            if touching { normal_force } else { 0.0 },
        ];
        row.extend(p.velocity[j0].to_vec());
        row.extend(p.omega[j0].to_vec());
        if let Some(j1) = j1 {
            row.extend(p.velocity[j1].to_vec());
            row.extend(p.omega[j1].to_vec());
        }
        rows.push(row);
        if touching {
            *started = true;
            *apart = 0;
            *max_overlap = max_overlap.max(overlap);
            // Non-zero: with --allow-tension the dashpot's pull at the end of the contact counts too; with the
            // clamp a contact that overlaps while separating faster than the spring recovers has exactly zero force.
            if normal_force != 0.0 {
                *contact_steps += 1;
            }
            *max_force = max_force.max(normal_force);
        } else if *started {
            *apart += 1;
            if *apart >= STEPS_AFTER_SEPARATION {
                break;
            }
        }
        let failed = if world.steps() >= max_steps {
            Err(ExperimentError::run_failed(format!(
                "no separation after {max_steps} steps of {dt:e} s ({} s, {} closed-form contact durations)",
                world.time(),
                world.time() / a.duration
            )))
        } else {
            if fault(world.steps()) {
                world.particles.velocity[j0] *= f64::NAN;
            }
            world.step().run_failed("step")
        };
        if let Err(e) = failed {
            // a failed run keeps the rows recorded so far
            let refs: Vec<&str> = header.iter().map(String::as_str).collect();
            exp.write_csv("time_series.csv", &refs, &st.rows)?;
            return Err(e);
        }
        progress.set_position(world.steps());
        if checkpoints.due(world.time()) {
            exp.save_checkpoint(&mut world, &inputs, &st)?;
        }
    }
    progress.finish();
    let Collision {
        rows,
        contact_steps,
        max_overlap,
        max_force,
        ..
    } = st;
    let j0 = index_of(&world, id0);
    let j1 = id1.map(|id| index_of(&world, id));
    let p = &world.particles;
    let v_after = p.velocity[j0];
    let w_after = p.omega[j0];
    let lever0 = if pair { up * r } else { up * -r };
    let (rel_before, rel_after, slip_after) = match j1 {
        None => (
            -v_before.dot(up),
            v_after.dot(up),
            v_after + D::ang_cross(w_after, lever0),
        ),
        Some(j1) => {
            let v1_after = p.velocity[j1];
            let cp0 = v_after + D::ang_cross(w_after, lever0);
            let cp1 = v1_after + D::ang_cross(p.omega[j1], -lever0);
            let v1b = v1_before.expect("pair");
            (
                (v_before - v1b).dot(up),
                (v1_after - v_after).dot(up),
                cp0 - cp1,
            )
        }
    };
    // Away from the contact: +up for the wall's particle, -up for the lower particle of a pair.
    let away = if pair {
        -slip_after.dot(up)
    } else {
        slip_after.dot(up)
    };
    let rebound_angle = slip_after.dot(tangent).atan2(away).to_degrees();
    let vx_before = v_before.dot(tangent);
    let tangential_restitution = (vx_before != 0.0).then(|| v_after.dot(tangent) / vx_before);

    let mut report = exp.report(cfg.dim);
    report
        .particles(world.particles.len())
        .stepping(world.steps(), dt);
    report.simulated_s = world.time();
    report.metric("contact_duration_s", contact_steps as f64 * dt);
    report.metric("max_overlap_m", max_overlap);
    report.metric("max_normal_force_n", max_force);
    report.metric_array("velocity_before_m_per_s", &v_before.to_vec());
    report.metric_array("velocity_after_m_per_s", &v_after.to_vec());
    spin_metric::<D>(&mut report, "spin_before_rad_per_s", w_before);
    spin_metric::<D>(&mut report, "spin_after_rad_per_s", w_after);
    if let Some(j1) = j1 {
        report.metric_array("target_velocity_after_m_per_s", &p.velocity[j1].to_vec());
        spin_metric::<D>(&mut report, "target_spin_after_rad_per_s", p.omega[j1]);
    }
    report.metric("restitution_normal", rel_after / rel_before);
    report.metric_opt("tangential_restitution", tangential_restitution);
    report.metric("rebound_angle_deg", rebound_angle);
    report.metric("energy_error", world.ledger().closure_error);
    report.metric("steps_in_contact", contact_steps as f64);

    // Against a wall the normal is fixed, and the normal motion does not depend on the tangential one. Two
    // particles that slide past each other turn their contact normal during the contact (by about
    // 2 |slip| t_c / (2 R)), which couples the two: the fixed-normal closed forms hold only for a head-on pair.
    let slip0 = {
        let s = v_before + D::ang_cross(w_before, lever0)
            - v1_before.map_or(D::Vector::ZERO, |v1| {
                v1 + D::ang_cross(ang::<D>(&cfg.target_spin), -lever0)
            });
        s - up * s.dot(up)
    };
    let head_on = !pair || (vx_before == 0.0 && (cfg.friction == 0.0 || slip0.length() == 0.0));
    if head_on {
        for (metric, value, source) in &a.refs {
            report.add_reference(metric, *value, source)?;
        }
    }
    if let Some((value, source)) = sliding_reference::<D>(cfg, &a, v_before, w_before, lever0) {
        if tangential_restitution.is_some() {
            report.add_reference("tangential_restitution", value, &source)?;
        }
    }

    report
        .parameter("target", cfg.target.as_str())
        .parameter("model", cfg.model.as_str())
        .parameter("radius_m", cfg.radius)
        .parameter("density_kg_per_m3", cfg.density)
        .parameter("kn_n_per_m", cfg.kn)
        .parameter("ks_n_per_m", cfg.ks)
        .parameter("youngs_pa", cfg.youngs)
        .parameter("poisson", cfg.poisson)
        .parameter("restitution", cfg.restitution)
        .parameter("friction", cfg.friction)
        .parameter("normal_speed_m_per_s", cfg.normal_speed)
        .parameter("tangential_speed_m_per_s", cfg.tangential_speed);
    spin_parameter::<D>(&mut report, "spin_rad_per_s", &cfg.spin);
    spin_parameter::<D>(&mut report, "target_spin_rad_per_s", &cfg.target_spin);
    report
        .parameter("allow_tension", cfg.allow_tension)
        .parameter("depth_m", cfg.depth)
        .parameter("dt_s", dt)
        .parameter("dt_source", dt_source)
        .parameter("steps_per_contact", cfg.steps_per_contact)
        .parameter("stable_dt_limit_s", limit)
        .parameter("gravity_m_per_s2", 0.0)
        .parameter("local_damping", false)
        .parameter("coulomb_cap", "total")
        .parameter("initial_gap_m", gap)
        .parameter("mass_kg", a.mass)
        .parameter("effective_mass_kg", a.m_eff)
        .parameter("effective_radius_m", a.r_eff)
        .parameter("approach_speed_m_per_s", a.v_rel)
        .parameter("damping_ratio", a.beta + 0.0)
        .parameter("expected_peak_overlap_m", a.expected_overlap)
        .parameter("closed_form_contact_duration_s", a.duration)
        .parameter("head_on", head_on);
    if cfg.model == Model::Hertz {
        report.parameter("effective_youngs_pa", a.e_star);
    }

    let refs: Vec<&str> = header.iter().map(String::as_str).collect();
    exp.write_csv("time_series.csv", &refs, &rows)?;
    let t: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    let f: Vec<f64> = rows.iter().map(|r| r[2]).collect();
    let title = format!(
        "Impact on a {}, {} law, {}D",
        cfg.target.as_str(),
        cfg.model.as_str(),
        cfg.dim
    );
    exp.write_plot(
        "normal_force.png",
        &LinePlot::new(title, "time (s)", "normal force (N)").series_xy("DEM", &t, &f),
    )?;
    Ok(report)
}

/// The tangential restitution of a contact that slides throughout (wall target only, where the closed-form
/// normal restitution is known): the friction impulse is `mu` times the normal impulse `m (1 + e) v_n`, so
/// `v_x' = v_x - sign(s) mu (1 + e) v_n`, valid while the contact-point slip `s` keeps its sign, i.e. when
/// `|s| > mu (1 + e) v_n (1 + m R^2 / I)` (Maw, Barber & Fawcett 1976; Wu, Thornton & Li 2003). `None` where it
/// does not apply (no friction, sticking, a slip not along x, a particle target).
fn sliding_reference<D: Dim>(
    cfg: &ImpactConfig,
    a: &Analytic,
    v: D::Vector,
    w: D::AngVector,
    lever: D::Vector,
) -> Option<(f64, String)> {
    if cfg.target != Target::Wall || cfg.friction == 0.0 || cfg.tangential_speed == 0.0 {
        return None;
    }
    let e = known_restitution(a)?;
    let up = D::up();
    let tangent = D::vector(1.0, 0.0, 0.0);
    let cp = v + D::ang_cross(w, lever);
    let slip = cp - up * cp.dot(up);
    let sx = slip.dot(tangent);
    if (slip - tangent * sx).length() > 1e-12 * slip.length().max(1e-300) || sx == 0.0 {
        return None;
    }
    let impulse_speed = cfg.friction * (1.0 + e) * cfg.normal_speed;
    let k = 1.0 / D::BALL_INERTIA_FACTOR; // m R^2 / I
    if sx.abs() <= impulse_speed * (1.0 + k) {
        return None;
    }
    let vx = v.dot(tangent);
    let value = (vx - sx.signum() * impulse_speed) / vx;
    (value != 0.0).then(|| {
        (
            value,
            format!(
                "analytic: sliding throughout the contact, v_x' = v_x - mu (1 + e) v_n with e = {e:.6} \
                 (Maw, Barber & Fawcett 1976; Wu, Thornton & Li 2003)"
            ),
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The clamped closed form: e = 1 at beta = 0, and below the tension-allowed e for beta > 0 it is larger
    /// (the clamp removes the dashpot's pull), with a shorter force duration.
    #[test]
    fn clamped_linear_limits() {
        let (phase, e) = clamped_linear(0.0);
        assert!((phase - PI).abs() < 1e-15 && (e - 1.0).abs() < 1e-15);
        for e_req in [0.9, 0.5, 0.1] {
            let b = damping_ratio_from_restitution(e_req);
            let (phase, e) = clamped_linear(b);
            assert!(phase < PI && e > e_req && e < 1.0, "{e_req}: {phase} {e}");
        }
    }
}
