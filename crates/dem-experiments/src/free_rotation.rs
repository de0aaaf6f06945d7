//! The `free_rotation` experiment of `CONTRACT.md`: a torque-free rigid body in 3D, stepped by the
//! library's rigid-body integrator ([`RigidBody`]: velocity Verlet with the NO_SQUISH free rotation of
//! `Dim::free_rotation`), compared with the analytic solution of Euler's equations in Jacobi elliptic
//! functions ([`TorqueFreeSolution`]).
//!
//! ## Frame
//! `--inertia I1,I2,I3` are the principal moments (kg m^2), `--omega W1,W2,W3` the initial angular velocity in
//! the body's principal frame (rad/s), `--orientation QW,QX,QY,QZ` the unit quaternion mapping body to world
//! (accepted when its norm is 1 within 1e-6, then normalised). The body's mass is 1 kg; it does not move.
//!
//! ## Measurement
//! Every step the body-frame angular velocity `q^-1 w` is read from the integrated state and written to
//! `omega_body.csv` (one row per step from t = 0). The world angular momentum and the kinetic energy are read
//! from the state before the first and after the last step. With pairwise distinct moments the analytic solution
//! gives the extra metrics `omega_body_error_max_rad_per_s` (largest |w - w_exact| over the run) and
//! `omega_body_analytic_after_rad_per_s`, and the references: the kinetic energy and `|L|` are conserved by the
//! exact motion, and `w1` at the end is the analytic one.
//!
//! ## Checkpoints
//! A run is microseconds per step. A checkpoint (`--checkpoint-every S`) holds the resolved inputs, the step and
//! the bits of the body's state; `--resume FILE` replays from t = 0, checks the state at that step has the same
//! bits (exit 1 otherwise) and continues: the result is the uninterrupted run's, bit for bit.

use crate::cli::CommonArgs;
use crate::error::{ExperimentError, Result};
use crate::experiment::Experiment;
use crate::output::{write_atomic, LinePlot};
use crate::report::Report;
use crate::validate::{parse_positive, vector};
use dem::dem_clump::euler::TorqueFreeSolution;
use dem::dem_integrator::RigidBody;
use dem_core::{DQuat, DVec3, D3};
use serde::{Deserialize, Serialize};
use std::io::Write;

/// Name of the experiment, as in `report.json`.
pub const NAME: &str = "free_rotation";

/// The flags of `free_rotation` (CONTRACT.md), with the common ones flattened in.
#[derive(Debug, Clone, clap::Parser)]
#[command(
    name = "free_rotation",
    version,
    about = "A torque-free rigid body (3D) against Euler's analytic solution",
    after_help = "Checkpoints: --checkpoint-every S saves the run (inputs, step, the state's bits); --resume FILE replays from t = 0, checks the saved bits and continues: the same bits as the uninterrupted run."
)]
pub struct FreeRotationCli {
    /// The flags every program takes.
    #[command(flatten)]
    pub common: CommonArgs,
    /// Principal moments I1,I2,I3, kg m^2 (each > 0).
    #[arg(long, value_name = "I1,I2,I3", default_value = "1,2,3")]
    pub inertia: String,
    /// Initial angular velocity in the principal frame, rad/s. The default spins close to the intermediate axis,
    /// which is unstable: the body flips over periodically (the Dzhanibekov effect).
    #[arg(long, value_name = "W1,W2,W3", default_value = "0.01,2,0.01")]
    pub omega: String,
    /// Initial orientation, the unit quaternion QW,QX,QY,QZ that maps body to world.
    #[arg(long, value_name = "QW,QX,QY,QZ", default_value = "1,0,0,0")]
    pub orientation: String,
    /// Time step, s.
    #[arg(long, value_name = "S", default_value_t = 1e-3, value_parser = parse_positive)]
    pub dt: f64,
    /// Simulated time, s: round(duration / dt) steps [default: 20 quick, 100 standard, 1000 paper].
    #[arg(long, value_name = "S", value_parser = parse_positive)]
    pub duration: Option<f64>,
}

/// The resolved inputs of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FreeRotationConfig {
    /// Principal moments, kg m^2.
    pub inertia: [f64; 3],
    /// Initial body-frame angular velocity, rad/s.
    pub omega: [f64; 3],
    /// Initial orientation (w, x, y, z), normalised.
    pub orientation: [f64; 4],
    /// Time step, s.
    pub dt: f64,
    /// Steps.
    pub steps: u64,
}

impl FreeRotationCli {
    /// Checks and resolves the flags (exit status 2 for a value wrong on its own).
    pub fn config(&self) -> Result<FreeRotationConfig> {
        self.common.dim_among(3, &[3])?;
        let i = vector("--inertia", &self.inertia, 3)?;
        if i.iter().any(|&x| x <= 0.0) {
            return Err(ExperimentError::bad_flag(
                "--inertia",
                &self.inertia,
                "every moment must be > 0",
            ));
        }
        let w = vector("--omega", &self.omega, 3)?;
        let q = vector("--orientation", &self.orientation, 4)?;
        let norm = q.iter().map(|x| x * x).sum::<f64>().sqrt();
        if (norm - 1.0).abs() > 1e-6 {
            return Err(ExperimentError::bad_flag(
                "--orientation",
                &self.orientation,
                format!("must be a unit quaternion (norm {norm})"),
            ));
        }
        let duration = self
            .duration
            .unwrap_or_else(|| self.common.fidelity.choose(20.0, 100.0, 1000.0));
        let steps = (duration / self.dt).round();
        if steps < 1.0 {
            return Err(ExperimentError::impossible(format!(
                "--duration {duration} s is less than half of --dt {} s: no step to take",
                self.dt
            )));
        }
        Ok(FreeRotationConfig {
            inertia: [i[0], i[1], i[2]],
            omega: [w[0], w[1], w[2]],
            orientation: [q[0] / norm, q[1] / norm, q[2] / norm, q[3] / norm],
            dt: self.dt,
            steps: steps as u64,
        })
    }
}

/// The body of a run at t = 0: mass 1 kg at the origin, world angular momentum `q (I w_body)`.
pub fn initial_body(cfg: &FreeRotationConfig) -> Result<RigidBody<D3>> {
    let [w, x, y, z] = cfg.orientation;
    let q = DQuat::from_xyzw(x, y, z, w).normalize();
    let inertia = DVec3::from(cfg.inertia);
    let mut b = RigidBody::<D3>::new(1.0, inertia, DVec3::ZERO, q).map_err(|e| {
        ExperimentError::bad_flag("--inertia", format!("{:?}", cfg.inertia), e.to_string())
    })?;
    b.angular_momentum = q * (inertia * DVec3::from(cfg.omega));
    Ok(b)
}

/// One velocity-Verlet step of a torque-free body (the kicks add nothing: no torque).
pub fn step(b: &mut RigidBody<D3>, dt: f64) {
    b.kick(0.5 * dt);
    b.drift(dt);
    b.kick(0.5 * dt);
}

/// The body-frame angular velocity, rad/s.
pub fn omega_body(b: &RigidBody<D3>) -> DVec3 {
    b.orientation.inverse() * b.omega()
}

fn state_bits(b: &RigidBody<D3>) -> Vec<u64> {
    let q = b.orientation;
    let l = b.angular_momentum;
    [q.x, q.y, q.z, q.w, l.x, l.y, l.z]
        .iter()
        .map(|v| v.to_bits())
        .collect()
}

/// A checkpoint (see the module docs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FreeRotationCheckpoint {
    /// Always `free_rotation`.
    pub experiment: String,
    /// The inputs.
    pub config: FreeRotationConfig,
    /// Steps completed.
    pub step: u64,
    /// Bits of the orientation (x, y, z, w) and of the world angular momentum at that step.
    pub state_bits: Vec<u64>,
}

impl FreeRotationCheckpoint {
    fn read(path: &std::path::Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| ExperimentError::bad_flag("--resume", path.display(), e.to_string()))?;
        let c: Self = serde_json::from_str(&text).map_err(|e| {
            ExperimentError::bad_flag(
                "--resume",
                path.display(),
                format!("not a free_rotation checkpoint: {e}"),
            )
        })?;
        if c.experiment != NAME {
            return Err(ExperimentError::bad_flag(
                "--resume",
                path.display(),
                format!("a checkpoint of '{}'", c.experiment),
            ));
        }
        Ok(c)
    }
}

/// Runs the experiment: the program's body.
pub fn run_free_rotation(exp: &mut Experiment, cli: &FreeRotationCli) -> Result<Report> {
    let from_flags = cli.config()?;
    let resume = match &cli.common.resume {
        None => None,
        Some(p) => Some(FreeRotationCheckpoint::read(p)?),
    };
    let cfg = resume.as_ref().map_or(from_flags, |c| c.config.clone());
    let mut body = initial_body(&cfg)?;
    let exact = TorqueFreeSolution::new(cfg.inertia, cfg.omega).ok();
    let l0 = body.angular_momentum;
    let e0 = body.kinetic_energy();
    let progress = exp.progress(cfg.steps, "rotating");
    let mut csv = exp.csv_writer(
        "omega_body.csv",
        &["time_s", "w1_rad_per_s", "w2_rad_per_s", "w3_rad_per_s"],
    )?;
    let stride = (cfg.steps / 2000).max(1);
    let (mut t_plot, mut w_plot, mut wa_plot) =
        (Vec::new(), [Vec::new(), Vec::new(), Vec::new()], Vec::new());
    let mut err_max: f64 = 0.0;
    let mut checkpoint_next = cli.common.checkpoint_every;
    for k in 0..=cfg.steps {
        if k > 0 {
            step(&mut body, cfg.dt);
        }
        let t = k as f64 * cfg.dt;
        let w = omega_body(&body);
        csv.row(&[t, w.x, w.y, w.z])?;
        if let Some(s) = &exact {
            let we = DVec3::from(s.omega(t));
            err_max = err_max.max((w - we).length());
            if k % stride == 0 {
                wa_plot.push(we.y);
            }
        }
        if k % stride == 0 {
            t_plot.push(t);
            for c in 0..3 {
                w_plot[c].push(w[c]);
            }
        }
        if let Some(c) = resume.as_ref().filter(|c| c.step == k) {
            if state_bits(&body) != c.state_bits {
                return Err(ExperimentError::run_failed(format!(
                    "--resume: the replayed state at step {k} differs from the checkpoint's: not the same run"
                )));
            }
        }
        if let Some(every) = checkpoint_next.filter(|e| t + 1e-12 * cfg.dt >= *e && k > 0) {
            let c = FreeRotationCheckpoint {
                experiment: NAME.into(),
                config: cfg.clone(),
                step: k,
                state_bits: state_bits(&body),
            };
            let path = exp.checkpoint_path(k, "json");
            let text = serde_json::to_string_pretty(&c).expect("serialisable");
            write_atomic(&path, |f| f.write_all(text.as_bytes()))?;
            let file = path
                .file_name()
                .map(|f| f.to_string_lossy().into_owned())
                .unwrap_or_default();
            exp.record_file(&file);
            checkpoint_next = Some(every + cli.common.checkpoint_every.unwrap_or(every));
        }
        progress.set_position(k);
    }
    progress.finish();
    csv.finish()?;
    if !(body.angular_momentum.is_finite() && body.orientation.is_finite()) {
        return Err(ExperimentError::run_failed(
            "the body's state went non-finite",
        ));
    }
    let mut plot = LinePlot::new(
        "Torque-free body: body-frame angular velocity",
        "time (s)",
        "rad/s",
    )
    .series_xy("w1", &t_plot, &w_plot[0])
    .series_xy("w2", &t_plot, &w_plot[1])
    .series_xy("w3", &t_plot, &w_plot[2]);
    if !wa_plot.is_empty() {
        plot = plot.series_xy("w2 analytic", &t_plot, &wa_plot);
    }
    exp.write_plot("omega_body.png", &plot)?;
    let w_end = omega_body(&body);
    let t_end = cfg.steps as f64 * cfg.dt;
    let mut r = exp.report(3);
    r.particles(1).stepping(cfg.steps, cfg.dt);
    r.parameter_serialized("inertia_kg_m2", &cfg.inertia)?
        .parameter_serialized("omega_body_rad_per_s", &cfg.omega)?
        .parameter_serialized("orientation", &cfg.orientation)?
        .parameter("dt_s", cfg.dt)
        .parameter("duration_s", t_end)
        .parameter("scheme", "velocity Verlet, NO_SQUISH symmetric splitting (Dullweber, Leimkuhler & McLachlan 1997)");
    r.metric_array("omega_body_after_rad_per_s", &w_end.to_array())
        .metric_array("angular_momentum_world_before_kg_m2_per_s", &l0.to_array())
        .metric_array(
            "angular_momentum_world_after_kg_m2_per_s",
            &body.angular_momentum.to_array(),
        )
        .metric("kinetic_energy_before_j", e0)
        .metric("kinetic_energy_after_j", body.kinetic_energy())
        .metric(
            "angular_momentum_norm_after_kg_m2_per_s",
            body.angular_momentum.length(),
        );
    r.add_reference(
        "kinetic_energy_after_j",
        e0,
        "analytic: torque-free motion conserves the kinetic energy",
    )?;
    r.add_reference(
        "angular_momentum_norm_after_kg_m2_per_s",
        l0.length(),
        "analytic: torque-free motion conserves the world angular momentum",
    )?;
    match &exact {
        Some(s) => {
            let we = s.omega(t_end);
            r.metric_array("omega_body_analytic_after_rad_per_s", &we)
                .metric("omega_body_error_max_rad_per_s", err_max)
                .metric("elliptic_parameter", s.parameter())
                .metric("period_s", s.period())
                .metric("omega_body_w1_after_rad_per_s", w_end.x);
            if we[0] != 0.0 {
                r.add_reference(
                    "omega_body_w1_after_rad_per_s",
                    we[0],
                    "analytic: Euler's equations in Jacobi elliptic functions (Landau & Lifshitz, Mechanics, sec. 37)",
                )?;
            }
        }
        None => {
            r.metric_null("omega_body_error_max_rad_per_s");
        }
    }
    Ok(r)
}
