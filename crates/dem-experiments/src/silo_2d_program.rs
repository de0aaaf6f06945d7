//! The `silo_2d` program (Coetzee & Els 2009, section 4, Table 2, Figures 9-11): the silo of
//! [`crate::silo_2d`] filled with corn and discharged through a central opening; the flow rate is the slope
//! of the mass in the silo between 60 and 40 kg, by the mass method and by the load method.
//!
//! Fidelity: `paper` is the paper's silo (310 mm x 500 mm fill, 730 mm depth: about 1900 clumps); `standard`
//! fills to 300 mm and `quick` to 120 mm, keeping the width (so the ratio of width and opening to grain size
//! is the paper's). The flow rate of a flat-bottomed silo does not depend on the fill height once it is above
//! about the width (Beverloo; Janssen's saturation), less so in a shallow fill, so a smaller fill changes the
//! result somewhat. The mass window (60 and 40 kg) and the times of the Figure 9 pictures (1, 3, 5, 7 s) scale
//! with the fill area, `(width x fill height) / (0.31 m x 0.5 m)`: the same drained fractions as the paper's.
//!
//! Outputs: `mass_vs_time.csv` (time, both methods) and `mass_vs_time.png` (Figures 10 and 11), `layers.png`
//! (Figure 9: the discs coloured by layer at t = 0 and the scaled 1, 3, 5, 7 s), `vtk/silo.pvd` (ParaView
//! series), `layers.csv` (layer of each particle by id: the VTK particle writer has no extra fields, so the
//! layer goes there, joined on `id`); with `--sweep-openings`, `sweep.csv`, `sweep_mass_vs_time.png`,
//! `beverloo.png` and one `mass_vs_time_wNN.csv` per opening.
//!
//! Choices (section 4 and what it leaves open): the fill is levelled at the fill height (the clumps above
//! it removed) and brought to Table 1's bulk density 778 kg/m^3 by the paper's own density ratio step
//! (section 3.2; our 2D clump packing is looser than PFC's, so 855 kg/m^3 gives about 680-710 kg/m^3);
//! discharged clumps are removed 50 mm below the floor; the load method is smoothed by a centred moving
//! average (`--load-window-s`, default 0.1 s), and both its raw and smoothed flow rates are reported;
//! the discharge damping is the paper's 0.1 (section 2.3). `--dim 3` runs a 3D slab instead
//! ([`crate::silo_slab`]): the same fill, discharge, outputs and checkpoints over [`SiloDim`] (the layer
//! pictures show the slab through its front glass), one opening.
//!
//! Checkpoints: `--checkpoint-every S` saves, at the gate's opening (the filled silo: the fill is not
//! checkpointed itself, so this keeps it once done) and then every S s of discharge, the world and the
//! program's state (the fill as measured, the series, pictures and VTK frames so far) through the harness
//! ([`Experiment::save_checkpoint`]); `--resume FILE` rebuilds the empty silo, opens the gate, restores the
//! state and continues: the same bits as the uninterrupted run, in 2D and in 3D (the slab reopens its slot,
//! the floor meshes, before the restore). Not with `--sweep-openings` (exit 2).

use crate::cli::CommonArgs;
use crate::error::{ExperimentError, Result, ResultExt};
use crate::experiment::{
    copy_resumed_frames, saved_frames, vtk_series_after, Experiment, Resumed, SavedFrames,
};
use crate::fidelity::Fidelity;
use crate::output::{CirclePanel, CirclePlot, LinePlot};
use crate::report::Report;
use crate::silo_2d::{
    empty_silo, fill_silo, open_gate, silo_load_mass, silo_mass, FilledSilo, SiloDim, SiloSpec,
    CORN_BULK_DENSITY, REMOVE_BELOW,
};
use crate::silo_flow::{beverloo_2d, centred_moving_average, fit_beverloo_2d, window_flow_rate};
use crate::validate::{parse_positive, positive};
use dem::dem_clump::builtin::CORN_WIDTH;
use dem::dem_contact::LinearHistory;
use dem::dem_integrator::TimeStep;
use dem_core::{D2, D3};

/// Name of the experiment, as in `report.json`.
pub const NAME: &str = "silo_2d";

/// Paper silo area (width x fill height), m^2: the scale of the mass window and picture times.
const PAPER_AREA: f64 = 0.31 * 0.5;

/// The flags of `silo_2d`.
#[derive(Debug, Clone, clap::Parser)]
#[command(
    name = "silo_2d",
    version,
    about = "2D silo discharge of corn (Coetzee & Els 2009, section 4)",
    after_help = "Checkpoints: --checkpoint-every S saves the discharge (the series, pictures, VTK frames) every S s of simulated time, in 2D and with --dim 3; --resume FILE continues it with the same bits. Not with --sweep-openings (exit status 2); the fill is not checkpointed (a kill there restarts the run), but the first checkpoint is the filled silo at the gate's opening, so a finished fill is kept."
)]
pub struct Silo2dCli {
    /// The flags every program takes.
    #[command(flatten)]
    pub common: CommonArgs,
    /// Opening width, mm (the paper: 45 and 80).
    #[arg(long, value_name = "MM", default_value_t = 45.0, value_parser = parse_positive)]
    pub opening_mm: f64,
    /// Run every opening of `--openings-mm` and fit the 2D Beverloo law.
    #[arg(long)]
    pub sweep_openings: bool,
    /// Openings of the sweep, mm, comma separated.
    #[arg(long, value_name = "MM,MM,...", default_value = "35,45,60,80")]
    pub openings_mm: String,
    /// Silo width, mm [default: 310, the paper's].
    #[arg(long, value_name = "MM", value_parser = parse_positive)]
    pub width_mm: Option<f64>,
    /// Fill height aimed at, mm [default: 120 quick, 300 standard, 500 paper].
    #[arg(long, value_name = "MM", value_parser = parse_positive)]
    pub fill_height_mm: Option<f64>,
    /// Longest discharge, s [default: long enough to pass the mass window and the last picture].
    #[arg(long, value_name = "S", value_parser = parse_positive)]
    pub max_discharge_s: Option<f64>,
    /// Sampling interval of the mass series, s (the load is averaged over it).
    #[arg(long, value_name = "S", default_value_t = 0.01, value_parser = parse_positive)]
    pub sample_interval_s: f64,
    /// Width of the centred moving average of the load method, s (the load cell's smoothing).
    #[arg(long, value_name = "S", default_value_t = 0.1, value_parser = parse_positive)]
    pub load_window_s: f64,
    /// Keep Table 1's particle density (855 kg/m^3) instead of the fill's density step to its bulk
    /// density (778 kg/m^3).
    #[arg(long)]
    pub no_density_step: bool,
    /// Time step of the discharge, s [default: the stable estimate x the safety factor].
    #[arg(long, value_name = "S", value_parser = parse_positive)]
    pub dt_s: Option<f64>,
    /// `--dim 3`: depth of the slab between its front and back glass, mm [default: 24 quick (two grain
    /// lengths, to fit the quick budget), 120 standard and paper (ten grain lengths)].
    #[arg(long, value_name = "MM", value_parser = parse_positive)]
    pub slab_depth_mm: Option<f64>,
    /// PFC local damping during the discharge, 0 <= alpha < 1.
    #[arg(long, value_name = "ALPHA", default_value_t = 0.1)]
    pub discharge_damping: f64,
    /// Factor on the particle stiffness, normal and shear, grains and glass (0 < f <= 1): a shortcut
    /// for a time step 1 / sqrt(f) times longer, stated in the report. Not a default anywhere: 1/9
    /// raised the quick 24 mm slab's 45 mm flow rate by 35 % (README).
    #[arg(long, value_name = "FACTOR", default_value_t = 1.0, value_parser = parse_positive)]
    pub stiffness_scale: f64,
    /// Time step as a fraction of the stable limit, fill and discharge (0 < f <= 1) [default: 0.2
    /// for `--dim 3 --fidelity quick` (a shortcut to fit the quick budget: about 8 steps per
    /// contact; its effect is measured in the README), else 0.1, the world's default].
    #[arg(long, value_name = "FACTOR", value_parser = parse_positive)]
    pub time_step_safety: Option<f64>,
}

/// One discharge: the series and the flow rates.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Discharge {
    /// Opening, m.
    pub opening: f64,
    /// Time since the gate opened, s.
    pub time: Vec<f64>,
    /// Mass method, kg.
    pub mass: Vec<f64>,
    /// Load method (averaged over each sampling interval), kg.
    pub load: Vec<f64>,
    /// Load method smoothed by the centred moving average of `Protocol::load_window`, kg (filled at the
    /// end).
    pub load_smoothed: Vec<f64>,
    /// Mass removed from the world below the opening so far, kg, per sample.
    pub removed: Vec<f64>,
    /// Flow rate by the mass method in the window, kg/s.
    pub flow_rate: Option<f64>,
    /// Flow rate by the smoothed load method in the window, kg/s.
    pub flow_rate_load: Option<f64>,
    /// Flow rate by the raw load method (sampling-interval means) in the window, kg/s.
    pub flow_rate_load_raw: Option<f64>,
    /// When the flow stopped (an arch over the opening, the mass method unchanged over the last second)
    /// above the window's lower mass: (mass it stopped at, kg; mass-method slope from the window's upper
    /// mass to where it stopped, kg/s, if it got below the upper mass).
    #[serde(default)]
    pub jam: Option<(f64, Option<f64>)>,
    /// Steps of the discharge.
    pub steps: u64,
    /// Time step, s.
    pub dt: f64,
    /// The world's time when the gate opened, s.
    pub start_time: f64,
}

/// The run's scaled protocol: mass window (kg) and picture times (s).
#[derive(Clone, Debug, PartialEq)]
pub struct Protocol {
    /// Upper and lower mass of the flow-rate window, kg (60 and 40 at the paper's size).
    pub window: (f64, f64),
    /// Times of the Figure 9 pictures after opening, s (1, 3, 5, 7 at the paper's size).
    pub pictures: Vec<f64>,
    /// Sampling interval, s.
    pub interval: f64,
    /// Width of the centred moving average of the load method, s.
    pub load_window: f64,
    /// Time step of the discharge, s (`None`: the world's stable estimate x its safety factor).
    pub dt: Option<f64>,
    /// Longest discharge, s.
    pub max_time: f64,
}

impl Protocol {
    /// The paper's protocol scaled by the fill area `area` (m^2) over the paper's 0.31 x 0.5 m^2.
    pub fn scaled(area: f64, interval: f64, load_window: f64, max_time: Option<f64>) -> Self {
        let s = area / PAPER_AREA;
        let pictures: Vec<f64> = [1.0, 3.0, 5.0, 7.0].iter().map(|t| t * s).collect();
        Self {
            window: (60.0 * s, 40.0 * s),
            max_time: max_time.unwrap_or(12.0 * s),
            pictures,
            interval,
            load_window,
            dt: None,
        }
    }
}

/// Opens the gate of `silo` (opening `opening`, m) and discharges until the mass method is below the lower
/// window mass and the last picture time has passed, or the silo holds less than 2 % of its fill, or
/// `protocol.max_time`. `each_sample(world, t)` runs after every sample (pictures, frames, progress,
/// checkpoints).
pub fn discharge<D: SiloDim>(
    silo: &mut FilledSilo<D>,
    opening: f64,
    protocol: &Protocol,
    each_sample: impl FnMut(&mut FilledSilo<D>, f64, &Discharge) -> Result<()>,
) -> Result<Discharge> {
    discharge_from(silo, opening, protocol, None, each_sample)
}

/// [`discharge`], or with `resumed` its continuation: the series so far, in a silo whose world holds the
/// state (gate open) at their last sample. Masses are the world's scaled by [`SiloDim::mass_scale`].
pub fn discharge_from<D: SiloDim>(
    silo: &mut FilledSilo<D>,
    opening: f64,
    protocol: &Protocol,
    resumed: Option<Discharge>,
    mut each_sample: impl FnMut(&mut FilledSilo<D>, f64, &Discharge) -> Result<()>,
) -> Result<Discharge> {
    let s = D::mass_scale(&silo.spec);
    let mut d = match resumed {
        Some(d) => d,
        None => {
            // the static weight before the gate opens (after it, the next evaluation has no gate)
            let load0 = silo_load_mass(&silo.world) * s;
            open_gate(silo, opening)?;
            // fixed for the discharge: removing grains must not change it
            let dt = match protocol.dt {
                Some(dt) => dt,
                None => silo.world.dt().run_failed("discharge time step")?,
            };
            silo.world.set_dt(dt).run_failed("discharge time step")?;
            // a --dt-s above the stable limit is refused here (exit 1, naming both)
            silo.world.prepare().run_failed("discharge time step")?;
            let d = Discharge {
                opening,
                time: vec![0.0],
                mass: vec![silo_mass(&silo.world) * s],
                load: vec![load0],
                load_smoothed: Vec::new(),
                removed: vec![0.0],
                flow_rate: None,
                flow_rate_load: None,
                flow_rate_load_raw: None,
                jam: None,
                steps: 0,
                dt,
                start_time: silo.world.time(),
            };
            each_sample(silo, 0.0, &d)?;
            d
        }
    };
    let per = ((protocol.interval / d.dt).round() as u64).max(1);
    let t0 = d.start_time;
    let last_picture = protocol.pictures.last().copied().unwrap_or(0.0);
    let fill_mass = silo.mass * s;
    // stop when past the window and the last picture, nearly empty, out of time, or jammed
    let done = |d: &Discharge| {
        let (t, m) = (d.time[d.time.len() - 1], d.mass[d.mass.len() - 1]);
        (m <= protocol.window.1 && t >= last_picture)
            || m < 0.02 * fill_mass
            || t >= protocol.max_time
            || jam(&d.time, &d.mass, protocol.window.0, protocol.window.1).is_some()
    };
    // a resumed series ends with a sample the stop test has not seen yet (the first one, at t = 0, is not
    // tested)
    if d.time.len() > 1 && done(&d) {
        return Ok(finish_discharge(d, protocol));
    }
    loop {
        let mut load = 0.0;
        for _ in 0..per {
            silo.world.step().run_failed("discharge step")?;
            load += silo_load_mass(&silo.world);
        }
        d.steps += per;
        let t = silo.world.time() - t0;
        let m = silo_mass(&silo.world) * s;
        // the discharged grains leave the world
        let out = silo.world.remove_where(|x| D::to_3d(x).y < -REMOVE_BELOW);
        let removed = d.removed.last().copied().unwrap_or(0.0) + out.mass * s;
        d.time.push(t);
        d.mass.push(m);
        d.load.push(load / per as f64 * s);
        d.removed.push(removed);
        each_sample(silo, t, &d)?;
        if done(&d) {
            break;
        }
    }
    Ok(finish_discharge(d, protocol))
}

/// A jam of a finished series (see [`Discharge::jam`]): the mass method has not changed over the last
/// second and is above `lo`.
fn jam(time: &[f64], mass: &[f64], hi: f64, lo: f64) -> Option<(f64, Option<f64>)> {
    let (&t_end, &m_end) = (time.last()?, mass.last()?);
    if m_end <= lo {
        return None;
    }
    let k = time.iter().position(|&t| t >= t_end - 1.0)?;
    if t_end - time[k] < 0.99 || mass[k..].iter().any(|&m| m != m_end) {
        return None;
    }
    let stop = mass.iter().position(|&m| m == m_end)?;
    Some((
        m_end,
        window_flow_rate(&time[..=stop], &mass[..=stop], hi, m_end),
    ))
}

/// The flow rates of a finished series.
fn finish_discharge(mut d: Discharge, protocol: &Protocol) -> Discharge {
    let (hi, lo) = protocol.window;
    let half = (0.5 * protocol.load_window / protocol.interval).round() as usize;
    d.load_smoothed = centred_moving_average(&d.load, half);
    d.flow_rate = window_flow_rate(&d.time, &d.mass, hi, lo);
    d.flow_rate_load = window_flow_rate(&d.time, &d.load_smoothed, hi, lo);
    d.flow_rate_load_raw = window_flow_rate(&d.time, &d.load, hi, lo);
    d.jam = jam(&d.time, &d.mass, hi, lo);
    d
}

fn layer_panel<D: SiloDim>(silo: &FilledSilo<D>, t: f64) -> CirclePanel {
    let p = &silo.world.particles;
    let half = 0.5 * silo.spec.width;
    let circles = (0..p.len())
        .map(|i| (i, D::to_3d(p.position[i])))
        .filter(|(_, x)| x.y > -0.05 && x.x.abs() < half + 0.02)
        .map(|(i, x)| {
            let layer = silo
                .layer_by_id
                .get(p.id[i].0 as usize)
                .copied()
                .unwrap_or(0);
            (x.x, x.y, p.radius[i], layer % 2)
        })
        .collect();
    let mass = silo_mass(&silo.world) * D::mass_scale(&silo.spec);
    CirclePanel {
        title: format!("t = {t:.2} s"),
        circles,
        notes: vec![format!("in silo {mass:.2} kg")],
    }
}

/// The spec of the run: the paper's silo (`dim` 2) or the slab ([`SiloSpec::slab`], `dim` 3) with the
/// flags' width, fill height, depth, damping and density step.
fn spec_for(exp: &Experiment, cli: &Silo2dCli, dim: u8) -> Result<SiloSpec> {
    let fill_height = cli
        .fill_height_mm
        .map(|h| h * 1e-3)
        .unwrap_or_else(|| exp.fidelity().choose(0.12, 0.3, 0.5));
    let mut spec = if dim == 3 {
        let depth = cli
            .slab_depth_mm
            .map(|d| d * 1e-3)
            .unwrap_or_else(|| exp.fidelity().choose(0.024, 0.12, 0.12));
        SiloSpec::slab(fill_height, depth, exp.seed())
    } else {
        SiloSpec {
            fill_height,
            ..SiloSpec::paper(exp.seed())
        }
    };
    if let Some(w) = cli.width_mm {
        spec.width = w * 1e-3;
    }
    if !(0.0..1.0).contains(&cli.discharge_damping) {
        return Err(ExperimentError::bad_flag(
            "--discharge-damping",
            cli.discharge_damping,
            "must be in [0, 1)",
        ));
    }
    spec.discharge_damping = cli.discharge_damping;
    let stiffness_scale = stiffness_scale(cli)?;
    spec.material.normal_stiffness *= stiffness_scale;
    spec.material.shear_stiffness *= stiffness_scale;
    if cli.no_density_step {
        spec.bulk_density_target = None;
    }
    spec.time_step_safety = time_step_safety(exp, cli, dim)?;
    Ok(spec)
}

/// The quick slab's time step safety factor (a shortcut: `--time-step-safety`).
pub const QUICK_SLAB_SAFETY: f64 = 0.2;

/// The time step safety factor, `--time-step-safety`: [`QUICK_SLAB_SAFETY`] for the quick slab,
/// else the world's default; above 1 is refused.
fn time_step_safety(exp: &Experiment, cli: &Silo2dCli, dim: u8) -> Result<f64> {
    let default = if dim == 3 && exp.fidelity() == Fidelity::Quick {
        QUICK_SLAB_SAFETY
    } else {
        TimeStep::DEFAULT_SAFETY
    };
    at_most_one(
        "--time-step-safety",
        cli.time_step_safety.unwrap_or(default),
        "must be in (0, 1]: a fraction of the stable time step",
    )
}

/// The report's note on the time step safety factor `safety`.
fn time_step_safety_parameter(r: &mut Report, safety: f64) {
    shortcut_parameter(
        r,
        "time_step_safety",
        safety,
        TimeStep::DEFAULT_SAFETY,
        "the world's default: 0.1 x the stable limit, about 16 steps per contact",
        "a shortcut: the time step is this fraction of the stable limit (0.1 is the default, \
         about 16 steps per contact), fill and discharge (its effect on the quick slab is \
         measured in the README)",
    );
}

/// The factor on the particle stiffness, `--stiffness-scale`; above 1 is refused.
fn stiffness_scale(cli: &Silo2dCli) -> Result<f64> {
    at_most_one(
        "--stiffness-scale",
        cli.stiffness_scale,
        "must be in (0, 1]: a shortcut softens, it does not stiffen",
    )
}

/// The report's note on the stiffness factor `scale`.
fn stiffness_scale_parameter(r: &mut Report, scale: f64) {
    shortcut_parameter(
        r,
        "stiffness_scale",
        scale,
        1.0,
        "the particle stiffness as calibrated",
        "a shortcut: the particle stiffness (grains and glass, normal and shear) times this \
         factor, for a time step 1 / sqrt(factor) times longer (its effect on the quick slab \
         is measured in the README)",
    );
}

/// A shortcut flag's value (already > 0 by its parser), refused above 1 with `why`.
fn at_most_one(flag: &str, value: f64, why: &str) -> Result<f64> {
    if value > 1.0 {
        return Err(ExperimentError::bad_flag(flag, value, why));
    }
    Ok(value)
}

/// A shortcut's two report parameters: `key` = `value` and `key_note`, which says whether
/// `value` is the `default` (`as_default`) or a shortcut (`as_shortcut`).
fn shortcut_parameter(
    r: &mut Report,
    key: &str,
    value: f64,
    default: f64,
    as_default: &str,
    as_shortcut: &str,
) {
    let note = if value == default {
        as_default
    } else {
        as_shortcut
    };
    r.parameter(key, value)
        .parameter(&format!("{key}_note"), note);
}

fn parse_openings(s: &str) -> Result<Vec<f64>> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| {
            ExperimentError::bad_flag("--openings-mm", s, "a comma-separated list of numbers")
        })?;
    if v.len() < 2 {
        return Err(ExperimentError::bad_flag(
            "--openings-mm",
            s,
            "at least two openings",
        ));
    }
    v.iter()
        .map(|&w| positive("--openings-mm", w).map(|w| w * 1e-3))
        .collect()
}

fn write_series(exp: &mut Experiment, file: &str, d: &Discharge) -> Result<()> {
    // the smoothed series exists once the discharge is finished (not in a failed run's CSV)
    let smoothed = if d.load_smoothed.len() == d.time.len() {
        d.load_smoothed.clone()
    } else {
        vec![f64::NAN; d.time.len()]
    };
    exp.write_csv_columns(
        file,
        &[
            "time_s",
            "mass_kg",
            "load_mass_kg",
            "load_mass_smoothed_kg",
            "removed_kg",
        ],
        &[&d.time, &d.mass, &d.load, &smoothed, &d.removed],
    )?;
    Ok(())
}

/// The fill as measured, for a resumed run (see [`FilledSilo`]).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
struct FillSummary {
    /// Clumps and particles after the fill.
    clumps: usize,
    particles: usize,
    layer_by_id: Vec<usize>,
    particle_density: f64,
    bulk_density_first: f64,
    mass: f64,
    height: f64,
    bulk_density: f64,
    fill_time: f64,
    settled: bool,
}

/// What a checkpoint of the discharge holds beside the world.
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
struct SiloState {
    fill: FillSummary,
    /// Rows of `layers.csv` (the grains at the end of the fill).
    layers: Vec<Vec<f64>>,
    /// The series so far.
    discharge: Option<Discharge>,
    /// Pictures taken so far, and the next picture's index.
    panels: Vec<CirclePanel>,
    next_picture: usize,
    /// Time of the next VTK frame, s, and the frames written (time, particle file, wall file).
    next_frame: f64,
    frames: SavedFrames,
    /// Set on resume.
    resumed: bool,
}

/// A checkpoint of the discharge read back.
type SiloResumed<D> = Resumed<D, LinearHistory<D>, SiloState>;

/// One opening's run: the silo at the end, the series, the fill as measured.
struct OpeningRun<D: SiloDim> {
    silo: FilledSilo<D>,
    discharge: Discharge,
    fill: FillSummary,
}

impl<D: SiloDim> OpeningRun<D> {
    /// Mass still in the world but below the floor (falling, not yet removed) at the end, kg (scaled).
    fn in_flight(&self) -> f64 {
        let s = D::mass_scale(&self.silo.spec);
        self.silo
            .world
            .clumps()
            .bodies()
            .iter()
            .filter(|b| D::to_3d(b.position).y <= 0.0)
            .map(|b| b.mass)
            .sum::<f64>()
            * s
    }
}

/// Runs the program: the body of `main`.
pub fn run_silo_2d(exp: &mut Experiment, cli: &Silo2dCli) -> Result<Report> {
    let dim = exp.common().dim_among(2, &[2, 3])?;
    if cli.sweep_openings {
        for (flag, given, why) in [
            (
                "--checkpoint-every",
                exp.common().checkpoint_every.is_some(),
                "not with --sweep-openings (checkpoints cover a single-opening run)",
            ),
            (
                "--resume",
                exp.common().resume.is_some(),
                "not with --sweep-openings (checkpoints cover a single-opening run)",
            ),
            (
                "--sweep-openings",
                dim == 3,
                "not with --dim 3 (the slab runs one opening)",
            ),
        ] {
            if given {
                return Err(ExperimentError::bad_flag(flag, "given", why));
            }
        }
    }
    let spec = spec_for(exp, cli, dim)?;
    // the key: the flags (less the common ones that do not change the results) and the scene they
    // resolve to, so that a binary whose defaults differ does not resume another scene's checkpoint
    let inputs = {
        let mut key = cli.clone();
        key.common = CommonArgs::default();
        crate::experiment::run_inputs(exp.common(), &(key, &spec))
    };
    let opening = cli.opening_mm * 1e-3;
    let openings = if cli.sweep_openings {
        parse_openings(&cli.openings_mm)?
    } else {
        vec![opening]
    };
    for &w in &openings {
        if w >= spec.width {
            return Err(ExperimentError::impossible(format!(
                "opening {} mm is not smaller than the silo width {} mm",
                w * 1e3,
                spec.width * 1e3
            )));
        }
    }
    let mut protocol = Protocol::scaled(
        spec.width * spec.fill_height,
        cli.sample_interval_s,
        cli.load_window_s,
        cli.max_discharge_s,
    );
    protocol.dt = cli.dt_s;
    if dim == 3 {
        let resumed = exp.resume::<D3, _, SiloState>(&inputs)?;
        let run = run_opening(exp, &spec, &protocol, opening, true, resumed, &inputs)?;
        let mut r = slab_report(exp, &spec, &protocol, &run)?;
        stiffness_scale_parameter(&mut r, stiffness_scale(cli)?);
        time_step_safety_parameter(&mut r, spec.time_step_safety);
        return Ok(r);
    }
    let mut resumed = exp.resume::<D2, _, SiloState>(&inputs)?;
    let mut runs = Vec::new();
    let mut first_fill = None;
    let mut in_flight = 0.0;
    for (k, &w) in openings.iter().enumerate() {
        let run = run_opening(exp, &spec, &protocol, w, k == 0, resumed.take(), &inputs)?;
        if cli.sweep_openings {
            write_series(
                exp,
                &format!("mass_vs_time_w{:.0}.csv", w * 1e3),
                &run.discharge,
            )?;
        }
        if first_fill.is_none() {
            in_flight = run.in_flight();
            first_fill = Some(run.fill);
        }
        runs.push(run.discharge);
    }
    let fill = first_fill.expect("at least one opening");
    let main = &runs[0];

    // Figures 10 and 11
    write_mass_plot(
        exp,
        format!("Mass in the silo, opening {:.0} mm", main.opening * 1e3),
        main,
        &protocol,
    )?;
    let (hi, lo) = protocol.window;
    let mut r = exp.report(2);
    r.particles(fill.particles)
        .stepping(runs.iter().map(|d| d.steps).sum(), main.dt);
    r.parameter("opening_m", main.opening)
        .parameter("width_m", spec.width)
        .parameter("fill_height_target_m", spec.fill_height)
        .parameter("depth_m", spec.depth)
        .parameter(
            "particle_density_table1_kg_per_m3",
            spec.material.particle_density,
        )
        .parameter("normal_stiffness_n_per_m", spec.material.normal_stiffness)
        .parameter("shear_stiffness_n_per_m", spec.material.shear_stiffness);
    stiffness_scale_parameter(&mut r, stiffness_scale(cli)?);
    r.parameter("friction", spec.material.friction)
        .parameter("glass_friction", spec.material.glass_friction)
        .parameter(
            "walls",
            "rigid glass of the particle's stiffness: every contact (grain-grain and grain-wall) \
             has k/2 (PFC: particle stiffnesses in series)",
        )
        .parameter("dashpot", "none (local damping only, as the paper)")
        .parameter("fill_damping", spec.fill_damping)
        .parameter("discharge_damping", spec.discharge_damping)
        .parameter("sizing_solid_fraction", spec.packing_fraction)
        .parameter("loose_fraction", spec.loose_fraction)
        .parameter("layers", spec.layers as u64)
        .parameter(
            "fill",
            "rained over the whole width from a loose sample above the silo, levelled at the fill height \
             (clumps above it removed), then the density step to the target bulk density",
        )
        .parameter("remove_below_floor_m", REMOVE_BELOW)
        .parameter("load_window_s", protocol.load_window)
        .parameter("window_high_kg", hi)
        .parameter("window_low_kg", lo)
        .parameter("window_scale", spec.width * spec.fill_height / PAPER_AREA)
        .parameter_serialized("picture_times_s", &protocol.pictures)?
        .parameter("sample_interval_s", protocol.interval)
        .parameter("max_discharge_s", protocol.max_time)
        .parameter("catch_floor_depth_m", spec.catch_depth())
        .parameter("sweep_openings", cli.sweep_openings);
    bulk_density_target_parameter(&mut r, &spec);
    discharge_metrics(&mut r, main, &fill, 1.0, in_flight);
    table2_references(&mut r, main, "DEM")?;
    r.add_reference(
        "bulk_density_kg_per_m3",
        spec.material.target("bulk_density_kg_per_m3").map_or(778.0, |t| t.value),
        "Coetzee & Els 2009, Table 1, measured bulk density (3D grains; a 2D disc packing need not match)",
    )?;

    if cli.sweep_openings {
        sweep_outputs(exp, &mut r, &runs, fill.bulk_density, spec.depth)?;
    }
    Ok(r)
}

/// `mass_vs_time.png` (Figures 10 and 11): both methods, the smoothed load, the window and the slope.
fn write_mass_plot(
    exp: &mut Experiment,
    title: String,
    main: &Discharge,
    protocol: &Protocol,
) -> Result<()> {
    let (hi, lo) = protocol.window;
    let t_end = *main.time.last().unwrap_or(&0.0);
    let mut plot = LinePlot::new(title, "time (s)", "mass (kg)")
        .series_xy("mass method", &main.time, &main.mass)
        .series_xy("load method", &main.time, &main.load)
        .series_xy(
            format!("load method, {:.2} s average", protocol.load_window),
            &main.time,
            &main.load_smoothed,
        )
        .series_xy("window", &[0.0, t_end], &[hi, hi])
        .series_xy(" ", &[0.0, t_end], &[lo, lo]);
    if let Some(q) = main.flow_rate {
        let i0 = main.mass.iter().position(|&m| m <= hi).unwrap_or(0);
        let t0 = main.time[i0];
        plot = plot.series_xy(
            format!("slope {q:.2} kg/s"),
            &[t0, t0 + (hi - lo) / q],
            &[main.mass[i0], main.mass[i0] - (hi - lo)],
        );
    }
    exp.write_plot("mass_vs_time.png", &plot)?;
    Ok(())
}

fn bulk_density_target_parameter(r: &mut Report, spec: &SiloSpec) {
    match spec.bulk_density_target {
        Some(v) => r.parameter("bulk_density_target_kg_per_m3", v),
        None => r.parameter(
            "bulk_density_target_kg_per_m3",
            "none: Table 1's particle density",
        ),
    };
}

/// The metrics of a discharge `main` and its `fill` (masses of the fill scaled by `scale`, as the
/// series are: [`SiloDim::mass_scale`]), `in_flight` kg below the floor at the end.
fn discharge_metrics(
    r: &mut Report,
    main: &Discharge,
    fill: &FillSummary,
    scale: f64,
    in_flight: f64,
) {
    r.metric_opt("flow_rate_kg_per_s", main.flow_rate)
        .metric_opt("flow_rate_load_method_kg_per_s", main.flow_rate_load)
        .metric_array("mass_vs_time_kg", &main.mass)
        .metric_opt(
            "flow_rate_load_method_raw_kg_per_s",
            main.flow_rate_load_raw,
        )
        .metric_array("load_mass_vs_time_kg", &main.load)
        .metric_array("load_mass_smoothed_vs_time_kg", &main.load_smoothed)
        .metric_array("removed_mass_vs_time_kg", &main.removed)
        .metric("in_flight_mass_end_kg", in_flight)
        .metric("jammed", if main.jam.is_some() { 1.0 } else { 0.0 })
        .metric_opt("jammed_at_kg", main.jam.map(|j| j.0))
        .metric_opt("flow_rate_before_jam_kg_per_s", main.jam.and_then(|j| j.1))
        .metric("particle_density_kg_per_m3", fill.particle_density)
        .metric(
            "bulk_density_before_density_step_kg_per_m3",
            fill.bulk_density_first,
        )
        .metric_array("time_s", &main.time)
        .metric("fill_mass_kg", fill.mass * scale)
        .metric("fill_height_m", fill.height)
        .metric("bulk_density_kg_per_m3", fill.bulk_density)
        .metric("fill_time_s", fill.fill_time)
        .metric("fill_settled", if fill.settled { 1.0 } else { 0.0 })
        .metric("clumps", fill.clumps as f64)
        .metric("discharge_s", *main.time.last().unwrap_or(&0.0));
}

/// Table 2's flow rates (experiment and the paper's DEM, labelled `dem`) for an opening of 45 or 80 mm.
fn table2_references(r: &mut Report, main: &Discharge, dem: &str) -> Result<()> {
    let near = |mm: f64| (main.opening * 1e3 - mm).abs() < 0.5;
    let refs: &[(f64, f64, f64)] = &[(80.0, 28.6, 30.8), (45.0, 7.0, 9.2)];
    for &(mm, experiment, paper_dem) in refs {
        if !near(mm) {
            continue;
        }
        let src = |what: &str| format!("Coetzee & Els 2009, Table 2, {what}, w = {mm:.0} mm");
        if main.flow_rate.is_some() {
            r.add_reference("flow_rate_kg_per_s", experiment, &src("experiment"))?;
            r.add_reference("flow_rate_kg_per_s", paper_dem, &src(dem))?;
        }
        if main.flow_rate_load.is_some() {
            r.add_reference(
                "flow_rate_load_method_kg_per_s",
                experiment,
                &src("experiment (load cell)"),
            )?;
        }
    }
    Ok(())
}

/// Fills the silo (or restores the checkpoint `resumed` into the empty silo with the gate open) and
/// discharges it through `opening` (m). The main run (`main_run`; not the other openings of a sweep)
/// writes `layers.csv`, the pictures (`layers.png`), the VTK series, the checkpoints and
/// `mass_vs_time.csv` (also the series so far of a run that fails part way).
fn run_opening<D: SiloDim>(
    exp: &mut Experiment,
    spec: &SiloSpec,
    protocol: &Protocol,
    opening: f64,
    main_run: bool,
    resumed: Option<SiloResumed<D>>,
    inputs: &str,
) -> Result<OpeningRun<D>> {
    let progress = exp.progress(1, &format!("filling (opening {:.0} mm)", opening * 1e3));
    let (mut silo, mut st) = match resumed {
        Some(r) => {
            // the scene as built, gate open (the discharge damping), then the checkpoint's state
            let (world, materials) = empty_silo::<D>(spec)?;
            let f = &r.protocol.fill;
            let mut silo = FilledSilo {
                world,
                spec: spec.clone(),
                layer_by_id: f.layer_by_id.clone(),
                particle_density: f.particle_density,
                bulk_density_first: f.bulk_density_first,
                mass: f.mass,
                height: f.height,
                bulk_density: f.bulk_density,
                fill_time: f.fill_time,
                settled: f.settled,
                materials,
            };
            open_gate(&mut silo, opening)?;
            silo.world.restore(r.world).run_failed("--resume")?;
            let mut st = r.protocol;
            // frames written before the checkpoint: into this run's directory, if elsewhere
            copy_resumed_frames(exp, &st.frames)?;
            st.resumed = true;
            (silo, st)
        }
        None => {
            let silo = fill_silo::<D>(spec)?;
            let p = &silo.world.particles;
            let layers: Vec<Vec<f64>> = if main_run {
                (0..p.len())
                    .map(|i| {
                        let layer = silo.layer_by_id[p.id[i].0 as usize];
                        let x = D::to_3d(p.position[i]);
                        vec![p.id[i].0 as f64, p.body[i] as f64, layer as f64, x.x, x.y]
                    })
                    .collect()
            } else {
                Vec::new()
            };
            let st = SiloState {
                fill: FillSummary {
                    clumps: silo.world.clumps().len(),
                    particles: silo.world.particles.len(),
                    layer_by_id: silo.layer_by_id.clone(),
                    particle_density: silo.particle_density,
                    bulk_density_first: silo.bulk_density_first,
                    mass: silo.mass,
                    height: silo.height,
                    bulk_density: silo.bulk_density,
                    fill_time: silo.fill_time,
                    settled: silo.settled,
                },
                layers,
                discharge: None,
                panels: Vec::new(),
                next_picture: 0,
                next_frame: 0.0,
                frames: Vec::new(),
                resumed: false,
            };
            (silo, st)
        }
    };
    progress.finish();
    if main_run {
        exp.write_csv(
            "layers.csv",
            &["id", "body", "layer", "x0_m", "y0_m"],
            &st.layers,
        )?;
    }
    let total = (protocol.max_time / protocol.interval).ceil() as u64;
    let progress = exp.progress(
        total,
        &format!("discharge, opening {:.0} mm", opening * 1e3),
    );
    let mut vtk = if main_run {
        Some(vtk_series_after(exp, "silo", &st.frames)?)
    } else {
        None
    };
    let vtk_every = 0.25 * protocol.pictures[0];
    let mut checkpoints = exp.checkpoint_schedule(
        st.discharge.as_ref().map_or(0.0, |d| d.start_time),
        silo.world.time(),
    );
    let start = st.discharge.take();
    let resumed_run = st.resumed;
    // the series so far, kept for the CSV of a run that fails part way
    let mut so_far: Option<Discharge> = start.clone();
    let outcome = discharge_from(&mut silo, opening, protocol, start, |silo, t, d| {
        so_far = Some(d.clone());
        progress.set_position(d.time.len() as u64 - 1);
        if main_run {
            if t == 0.0
                || (st.next_picture < protocol.pictures.len()
                    && t >= protocol.pictures[st.next_picture])
            {
                st.panels.push(layer_panel(silo, t));
                if t > 0.0 {
                    st.next_picture += 1;
                }
            }
            if let Some(v) = vtk.as_mut() {
                if t >= st.next_frame {
                    let w = &silo.world;
                    v.write_frame_with_mesh(t, &w.particles, &w.walls, &D::frame_meshes(w)?)?;
                    st.next_frame += vtk_every;
                }
            }
        }
        if t == 0.0 && !resumed_run {
            // the schedule counts from the gate's opening, and its first checkpoint is the filled
            // silo with the gate open: the fill, not checkpointed itself, is kept once done
            checkpoints = exp.checkpoint_schedule_after_fill(d.start_time, None);
        }
        if main_run && checkpoints.due(silo.world.time()) {
            st.frames = vtk.as_ref().map_or(Vec::new(), saved_frames);
            st.discharge = Some(d.clone());
            exp.save_checkpoint(&mut silo.world, inputs, &st)?;
            st.discharge = None;
        }
        Ok(())
    });
    let d = match outcome {
        Ok(d) => d,
        Err(e) => {
            // keep the series up to the failure (the VTK frames are on disk already)
            if let Some(d) = so_far.filter(|_| main_run) {
                write_series(exp, "mass_vs_time.csv", &d)?;
                exp.record_file("vtk/silo.pvd");
            }
            return Err(e);
        }
    };
    let panels = std::mem::take(&mut st.panels);
    progress.finish();
    if main_run {
        CirclePlot {
            panels,
            panel_size: (360, 640),
        }
        .write_png(exp.path("layers.png"))?;
        exp.record_file("layers.png");
        exp.record_file("vtk/silo.pvd");
        exp.record_file("vtk/silo_walls.pvd");
        write_series(exp, "mass_vs_time.csv", &d)?;
    }
    Ok(OpeningRun {
        silo,
        discharge: d,
        fill: st.fill,
    })
}

fn sweep_outputs(
    exp: &mut Experiment,
    r: &mut Report,
    runs: &[Discharge],
    bulk_density: f64,
    depth: f64,
) -> Result<()> {
    let w: Vec<f64> = runs.iter().map(|d| d.opening).collect();
    let q: Vec<f64> = runs
        .iter()
        .map(|d| d.flow_rate.unwrap_or(f64::NAN))
        .collect();
    let ql: Vec<f64> = runs
        .iter()
        .map(|d| d.flow_rate_load.unwrap_or(f64::NAN))
        .collect();
    exp.write_csv_columns(
        "sweep.csv",
        &[
            "opening_m",
            "flow_rate_kg_per_s",
            "flow_rate_load_method_kg_per_s",
        ],
        &[&w, &q, &ql],
    )?;
    let mut plot = LinePlot::new("Mass in the silo (mass method)", "time (s)", "mass (kg)");
    for d in runs {
        plot = plot.series_xy(format!("w = {:.0} mm", d.opening * 1e3), &d.time, &d.mass);
    }
    exp.write_plot("sweep_mass_vs_time.png", &plot)?;
    // the openings whose series passed the window (a jammed or too short one has no rate: listed apart,
    // the report holds finite numbers only)
    let ok: Vec<usize> = (0..w.len()).filter(|&i| q[i].is_finite()).collect();
    let none: Vec<f64> = (0..w.len())
        .filter(|&i| !q[i].is_finite())
        .map(|i| w[i])
        .collect();
    r.metric_array(
        "sweep_openings_m",
        &ok.iter().map(|&i| w[i]).collect::<Vec<_>>(),
    )
    .metric_array(
        "sweep_flow_rate_kg_per_s",
        &ok.iter().map(|&i| q[i]).collect::<Vec<_>>(),
    )
    .metric_array("sweep_openings_without_rate_m", &none);
    if ok.len() < 2 {
        r.metric_null("beverloo_c").metric_null("beverloo_k");
        return Ok(());
    }
    let ww: Vec<f64> = ok.iter().map(|&i| w[i]).collect();
    let per_depth: Vec<f64> = ok.iter().map(|&i| q[i] / depth).collect();
    let d = CORN_WIDTH;
    let fit = fit_beverloo_2d(&ww, &per_depth, bulk_density, crate::silo_2d::G, d)?;
    r.metric("beverloo_c", fit.c)
        .metric("beverloo_k", fit.k)
        .metric("beverloo_rms_residual_kg_per_s", fit.rms_residual * depth)
        .parameter("beverloo_grain_size_m", d)
        .parameter("beverloo_bulk_density_kg_per_m3", bulk_density);
    let xs: Vec<f64> = (0..=50)
        .map(|i| ww[0] * 0.8 + (ww[ww.len() - 1] * 1.1 - ww[0] * 0.8) * i as f64 / 50.0)
        .collect();
    let ys: Vec<f64> = xs
        .iter()
        .map(|&x| beverloo_2d(fit.c, fit.k, bulk_density, crate::silo_2d::G, x, d) * depth)
        .collect();
    let qq: Vec<f64> = ok.iter().map(|&i| q[i]).collect();
    let mm = |v: &[f64]| v.iter().map(|x| x * 1e3).collect::<Vec<_>>();
    exp.write_plot(
        "beverloo.png",
        &LinePlot::new(
            format!("2D Beverloo fit: C = {:.3}, k = {:.2}", fit.c, fit.k),
            "opening (mm)",
            "flow rate (kg/s)",
        )
        .series_xy("fit", &mm(&xs), &ys)
        .series_xy("DEM", &mm(&ww), &qq)
        .series_xy("experiment (Table 2)", &[45.0, 80.0], &[7.0, 28.6]),
    )?;
    Ok(())
}

/// `--dim 3`: the report of the slab of [`crate::silo_slab`] (one opening), masses scaled to the 730 mm
/// depth; writes `mass_vs_time.png`.
fn slab_report(
    exp: &mut Experiment,
    spec: &SiloSpec,
    protocol: &Protocol,
    run: &OpeningRun<D3>,
) -> Result<Report> {
    use crate::silo_slab::PAPER_DEPTH;
    let (d, fill, depth) = (&run.discharge, &run.fill, spec.depth);
    write_mass_plot(
        exp,
        format!(
            "3D slab {:.0} mm deep, opening {:.0} mm (scaled to 730 mm)",
            depth * 1e3,
            d.opening * 1e3
        ),
        d,
        protocol,
    )?;
    let (hi, lo) = protocol.window;
    let scale = D3::mass_scale(spec);
    let (kn, ks) = D3::stiffness(spec);
    let mut r = exp.report(3);
    r.particles(fill.particles).stepping(d.steps, d.dt);
    r.parameter("opening_m", d.opening)
        .parameter("width_m", spec.width)
        .parameter("fill_height_target_m", spec.fill_height)
        .parameter("slab_depth_m", depth)
        .parameter("depth_scaled_to_m", PAPER_DEPTH)
        .parameter(
            "grain",
            "two overlapping spheres of the 2D corn discs' radii and centre distance",
        )
        .parameter("normal_stiffness_n_per_m", kn)
        .parameter("shear_stiffness_n_per_m", ks)
        .parameter(
            "stiffness_rule",
            "2D particle stiffness x 2 r / 0.73 m (same overlap at the same pressure), r = 4 mm",
        )
        .parameter("friction", spec.material.friction)
        .parameter("glass_friction", spec.material.glass_friction)
        .parameter(
            "walls",
            "glass planes left, right, front, back; floor two mesh rectangles",
        )
        .parameter("fill_damping", spec.fill_damping)
        .parameter("discharge_damping", spec.discharge_damping)
        .parameter("sizing_solid_fraction", spec.packing_fraction)
        .parameter("loose_fraction", spec.loose_fraction)
        .parameter("layers", spec.layers as u64)
        .parameter("window_high_kg", hi)
        .parameter("window_low_kg", lo)
        .parameter_serialized("picture_times_s", &protocol.pictures)?
        .parameter("sample_interval_s", protocol.interval)
        .parameter("load_window_s", protocol.load_window)
        .parameter("max_discharge_s", protocol.max_time)
        .parameter("remove_below_floor_m", REMOVE_BELOW);
    bulk_density_target_parameter(&mut r, spec);
    discharge_metrics(&mut r, d, fill, scale, run.in_flight());
    r.metric("slab_fill_mass_kg", fill.mass);
    table2_references(&mut r, d, "DEM (2D)")?;
    r.add_reference(
        "bulk_density_kg_per_m3",
        CORN_BULK_DENSITY,
        "Coetzee & Els 2009, Table 1, measured bulk density",
    )?;
    Ok(r)
}

#[cfg(test)]
mod tests {
    use super::{jam, spec_for, Silo2dCli};
    use crate::experiment::Experiment;
    use crate::materials::BulkMaterial;
    use crate::silo_2d::SiloDim;
    use clap::Parser;
    use dem_core::D3;

    /// `--stiffness-scale 0.25` multiplies the corn's normal and shear stiffness by 0.25 in 2D and in the
    /// slab (whose rule scales the 2D stiffness by 2 r / 0.73 m after it); the default keeps them.
    #[test]
    fn the_stiffness_scale_softens_the_grains() {
        let dir = std::env::temp_dir().join(format!("silo-stiffness-{}", std::process::id()));
        let out = dir.to_str().unwrap();
        let corn = BulkMaterial::corn();
        for (args, f) in [
            (vec!["silo_2d", "--quiet", "--out", out], 1.0),
            (
                vec![
                    "silo_2d",
                    "--quiet",
                    "--out",
                    out,
                    "--stiffness-scale",
                    "0.25",
                ],
                0.25,
            ),
        ] {
            let cli = Silo2dCli::try_parse_from(args).unwrap();
            let exp = Experiment::new("silo_2d", &cli.common).unwrap();
            let s2 = spec_for(&exp, &cli, 2).unwrap();
            assert_eq!(s2.material.normal_stiffness, corn.normal_stiffness * f);
            assert_eq!(s2.material.shear_stiffness, corn.shear_stiffness * f);
            let s3 = spec_for(&exp, &cli, 3).unwrap();
            let (kn3, _) = D3::stiffness(&s3);
            let rule =
                2.0 * 0.5 * dem::dem_clump::builtin::CORN_WIDTH / crate::silo_slab::PAPER_DEPTH;
            assert!((kn3 - corn.normal_stiffness * f * rule).abs() < 1e-9 * kn3);
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// The time step safety factor: 0.2 for the quick slab only (the stated shortcut), 0.1 (the
    /// world's default) in 2D and for the slab at standard and paper, `--time-step-safety`
    /// overrides it; the worlds of both dimensions take it as their `safety_factor`.
    #[test]
    fn only_the_quick_slab_takes_the_longer_time_step() {
        use super::QUICK_SLAB_SAFETY as Q;
        use dem::dem_integrator::{LocalDamping, TimeStep};
        use dem_core::D2;
        let dir = std::env::temp_dir().join(format!("silo-safety-{}", std::process::id()));
        let out = dir.to_str().unwrap();
        let damping = LocalDamping::new(0.7).unwrap();
        let d = TimeStep::DEFAULT_SAFETY;
        for (fidelity, flag, want2, want3) in [
            ("quick", None, d, Q),
            ("standard", None, d, d),
            ("paper", None, d, d),
            ("quick", Some("0.1"), 0.1, 0.1),
            ("paper", Some("0.3"), 0.3, 0.3),
        ] {
            let mut args = vec!["silo_2d", "--quiet", "--out", out, "--fidelity", fidelity];
            if let Some(f) = flag {
                args.extend(["--time-step-safety", f]);
            }
            let cli = Silo2dCli::try_parse_from(args).unwrap();
            let exp = Experiment::new("silo_2d", &cli.common).unwrap();
            let s2 = spec_for(&exp, &cli, 2).unwrap();
            let s3 = spec_for(&exp, &cli, 3).unwrap();
            assert_eq!(s2.time_step_safety, want2, "{fidelity} {flag:?}");
            assert_eq!(s3.time_step_safety, want3, "{fidelity} {flag:?}");
            assert_eq!(D2::config(&s2, damping).safety_factor, want2);
            assert_eq!(D3::config(&s3, damping).safety_factor, want3);
        }
        assert_eq!(Q, 0.2);
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// A discharge at 10 kg/s from 80 kg that stops at 45 kg (above the 40 kg end of the window) and
    /// stays there 1.5 s is a jam at 45 kg with the slope from 60 kg to the stop, 10 kg/s (1e-9); the
    /// same series still falling at its end, or stopping below 40 kg, is not.
    #[test]
    fn a_stopped_flow_above_the_window_is_a_jam() {
        let t: Vec<f64> = (0..500).map(|i| i as f64 * 0.01).collect();
        let m: Vec<f64> = t.iter().map(|&t| (80.0 - 10.0 * t).max(45.0)).collect();
        let (at, q) = jam(&t, &m, 60.0, 40.0).unwrap();
        assert_eq!(at, 45.0);
        assert!((q.unwrap() - 10.0).abs() < 1e-9, "{q:?}");
        let falling: Vec<f64> = t.iter().map(|&t| 80.0 - 5.0 * t).collect();
        assert_eq!(jam(&t, &falling, 60.0, 40.0), None);
        let empty: Vec<f64> = t.iter().map(|&t| (80.0 - 10.0 * t).max(30.0)).collect();
        assert_eq!(jam(&t, &empty, 60.0, 40.0), None);
    }
}
