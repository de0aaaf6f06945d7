//! The `clump_gallery` program: the built-in clump templates (corn in 2D, the four gravel shapes in 3D) with
//! their mass properties, and a seeded gravel sample drawn from the shape and size distributions and placed
//! without overlap in a box, with its report (achieved against requested distributions).
//!
//! Outputs: `templates.png` (each template seen along its principal axis 3: axes 1-2), `templates_side.png`
//! (along axis 2: axes 1-3), `gravel_sample.png` (top and side views of the sample), `gravel_sample.csv` (one
//! row per clump), `figure20_shapes.png` (the shape fractions, requested and sampled: the paper's Figure 20),
//! `figure21_sizes.png` (each shape's cumulative size distribution over the sieves, requested and sampled:
//! Figure 21), `sample_report.json` (the full [`SampleReport`]) and `report.json`.
//!
//! Densities: corn 855 kg/m^3 (Coetzee & Els 2009, Table 1, calibrated particle density), per metre of depth
//! in 2D; gravel 2650 kg/m^3 (a typical rock density, assumed: the paper's value is not legible in our copy).

use crate::cli::CommonArgs;
use crate::error::{ExperimentError, Result};
use crate::experiment::Experiment;
use crate::output::{CirclePanel, CirclePlot, LinePlot};
use crate::report::Report;
use crate::validate::{parse_count, parse_positive, vector};
use dem::dem_clump::builtin;
use dem::dem_clump::generate::{generate, Container, SampleReport, SampleSettings, SampleTarget};
use dem::dem_clump::{ClumpDim, ClumpTemplate, MassMethod, MassProperties};
use dem_core::{DVec3, VecOps, D2, D3};
use std::io::Write;

/// Name of the experiment, as in `report.json`.
pub const NAME: &str = "clump_gallery";

/// Corn particle density, kg/m^3 (Coetzee & Els 2009, Table 1).
pub const CORN_DENSITY: f64 = 855.0;

/// The flags of `clump_gallery`.
#[derive(Debug, Clone, clap::Parser)]
#[command(
    name = "clump_gallery",
    version,
    about = "Built-in clump templates and a sampled gravel batch",
    after_help = "Checkpoints: none. The program generates samples and draws them, with no time loop: --checkpoint-every and --resume are refused (exit status 2)."
)]
pub struct ClumpGalleryCli {
    /// The flags every program takes.
    #[command(flatten)]
    pub common: CommonArgs,
    /// Clumps in the gravel sample [default: 300 quick, 1000 standard, 3000 paper].
    #[arg(long, value_name = "N", value_parser = parse_count)]
    pub count: Option<usize>,
    /// Gravel density, kg/m^3.
    #[arg(long, value_name = "KG_PER_M3", default_value_t = 2650.0, value_parser = parse_positive)]
    pub density: f64,
    /// The box the sample is placed in, LX,LY,LZ (m), corner at the origin [default: sized for a solid
    /// fraction of about 0.08].
    #[arg(long, value_name = "LX,LY,LZ")]
    pub container: Option<String>,
}

fn template_panel<D: ClumpDim>(
    name: &str,
    p: &MassProperties<D>,
    axes: (usize, usize),
) -> CirclePanel {
    let circles = p
        .body_offsets
        .iter()
        .zip(&p.radii)
        .map(|(b, r)| {
            let b = D::to_3d(*b);
            (b[axes.0] * 1e3, b[axes.1] * 1e3, r * 1e3, 0)
        })
        .collect();
    let inertia: Vec<String> = p
        .principal_inertia
        .to_vec()
        .iter()
        .map(|i| format!("{i:.3e}"))
        .collect();
    let [l, w, h] = p.dimensions();
    let mut notes = vec![
        format!("mass {:.4e} kg, volume {:.4e} m3", p.mass, p.volume),
        format!("principal I [kg m2]: {}", inertia.join(", ")),
        format!(
            "L x W x H = {:.2} x {:.2} x {:.2} mm",
            l * 1e3,
            w * 1e3,
            h * 1e3
        ),
        format!(
            "L/W = {:.3}, sieve size {:.2} mm",
            p.aspect_length_width(),
            p.sieve_size() * 1e3
        ),
    ];
    if !D::PLANAR {
        notes.push(format!("L/H = {:.3}", p.aspect_length_height()));
    }
    CirclePanel {
        title: format!("{name} (mm, principal axes {}-{})", axes.0 + 1, axes.1 + 1),
        circles,
        notes,
    }
}

fn template_metrics<D: ClumpDim>(
    r: &mut Report,
    name: &str,
    t: &ClumpTemplate<D>,
    p: &MassProperties<D>,
    depth: f64,
) -> Result<()> {
    r.metric(&format!("{name}_mass_kg"), p.mass)
        .metric(&format!("{name}_volume_m3"), p.volume)
        .metric_array(
            &format!("{name}_principal_inertia_kg_m2"),
            &p.principal_inertia.to_vec(),
        )
        .metric_array(
            &format!("{name}_centre_of_mass_m"),
            &p.centre_of_mass.to_vec(),
        )
        .metric_array(&format!("{name}_dimensions_m"), &p.dimensions())
        .metric(
            &format!("{name}_aspect_length_width"),
            p.aspect_length_width(),
        )
        .metric(&format!("{name}_sieve_size_m"), p.sieve_size());
    if !D::PLANAR {
        r.metric(
            &format!("{name}_aspect_length_height"),
            p.aspect_length_height(),
        );
    }
    let sum = t
        .mass_properties(p.density, depth, MassMethod::SumOfMembers)
        .map_err(|e| ExperimentError::run_failed(e.to_string()))?;
    r.metric(
        &format!("{name}_sum_of_members_mass_ratio"),
        sum.mass / p.mass,
    );
    Ok(())
}

/// Runs the program: the body of `main`.
pub fn run_clump_gallery(exp: &mut Experiment, cli: &ClumpGalleryCli) -> Result<Report> {
    exp.common().refuse_checkpoints(
        "clump_gallery generates samples and draws them: no time loop to checkpoint",
    )?;
    let count = cli
        .count
        .unwrap_or_else(|| exp.fidelity().choose(300, 1000, 3000));
    let gravel = [
        builtin::gravel_elongated(),
        builtin::gravel_pyramid(),
        builtin::gravel_flat(),
        builtin::gravel_sphere(),
    ];
    let err = |e: dem::dem_clump::ClumpError| ExperimentError::run_failed(e.to_string());
    let corn = builtin::corn();
    let corn_p = corn
        .mass_properties(CORN_DENSITY, 1.0, MassMethod::Union)
        .map_err(err)?;
    let gp: Vec<MassProperties<D3>> = gravel
        .iter()
        .map(|t| t.mass_properties(cli.density, 1.0, MassMethod::Union))
        .collect::<std::result::Result<_, _>>()
        .map_err(err)?;
    let mut top = vec![template_panel::<D2>("corn (2D)", &corn_p, (0, 1))];
    let mut side = vec![template_panel::<D2>("corn (2D)", &corn_p, (0, 1))];
    for (t, p) in gravel.iter().zip(&gp) {
        top.push(template_panel(t.name(), p, (0, 1)));
        side.push(template_panel(t.name(), p, (0, 2)));
    }
    for (file, panels) in [("templates.png", top), ("templates_side.png", side)] {
        CirclePlot {
            panels,
            panel_size: (420, 420),
        }
        .write_png(exp.path(file))?;
        exp.record_file(file);
    }
    // the sample
    let shapes = builtin::gravel_distribution().map_err(err)?;
    let mean_volume: f64 = shapes
        .entries
        .iter()
        .zip(&gp)
        .map(|(e, p)| {
            // the mean of size^3 over the sieve distribution, by its quantiles
            let m3: f64 = (0..100)
                .map(|k| (e.size.quantile((k as f64 + 0.5) / 100.0) / p.sieve_size()).powi(3))
                .sum::<f64>()
                / 100.0;
            e.fraction * p.volume * m3
        })
        .sum();
    let size = match &cli.container {
        Some(s) => {
            let v = vector("--container", s, 3)?;
            if v.iter().any(|&x| x <= 0.0) {
                return Err(ExperimentError::bad_flag(
                    "--container",
                    s,
                    "every side must be > 0",
                ));
            }
            DVec3::new(v[0], v[1], v[2])
        }
        None => {
            let side = (count as f64 * mean_volume / 0.08).cbrt();
            DVec3::splat(side)
        }
    };
    let container = Container::<D3>::Box {
        min: DVec3::ZERO,
        max: size,
    };
    let mut settings = SampleSettings::new(cli.density);
    settings.seed = exp.seed();
    let sample = generate(&shapes, &container, SampleTarget::Count(count), &settings)
        .map_err(|e| ExperimentError::impossible(e.to_string()))?;
    let rep: &SampleReport = &sample.report;
    let mut top = CirclePanel {
        title: "gravel sample, top (mm)".into(),
        ..Default::default()
    };
    let mut front = CirclePanel {
        title: "gravel sample, side (mm)".into(),
        ..Default::default()
    };
    let mut rows = Vec::new();
    for c in &sample.clumps {
        for (m, r) in c.member_centres().iter().zip(&c.properties.radii) {
            top.circles
                .push((m.x * 1e3, m.y * 1e3, r * 1e3, c.template));
            front
                .circles
                .push((m.x * 1e3, m.z * 1e3, r * 1e3, c.template));
        }
        let p = &c.properties;
        rows.push(vec![
            c.template as f64,
            c.size,
            c.scale,
            c.position.x,
            c.position.y,
            c.position.z,
            p.mass,
            p.principal_inertia.x,
            p.principal_inertia.y,
            p.principal_inertia.z,
            p.aspect_length_width(),
            p.aspect_length_height(),
        ]);
    }
    top.notes = rep
        .templates
        .iter()
        .enumerate()
        .map(|(k, t)| format!("colour {k}: {} ({} clumps)", t.name, t.count))
        .collect();
    CirclePlot {
        panels: vec![top, front],
        panel_size: (600, 600),
    }
    .write_png(exp.path("gravel_sample.png"))?;
    exp.record_file("gravel_sample.png");
    exp.write_csv(
        "gravel_sample.csv",
        &[
            "template",
            "size_m",
            "scale",
            "x_m",
            "y_m",
            "z_m",
            "mass_kg",
            "i1_kg_m2",
            "i2_kg_m2",
            "i3_kg_m2",
            "aspect_length_width",
            "aspect_length_height",
        ],
        rows,
    )?;
    // Figure 20: the shape distribution, requested against achieved (by count)
    let idx: Vec<f64> = (1..=rep.templates.len()).map(|k| k as f64).collect();
    let req: Vec<f64> = rep.templates.iter().map(|t| t.requested_fraction).collect();
    let got: Vec<f64> = rep.templates.iter().map(|t| t.achieved_fraction).collect();
    exp.write_plot(
        "figure20_shapes.png",
        &LinePlot::new(
            "Gravel shape distribution (Figure 20): 1 elongated, 2 pyramid, 3 flat, 4 sphere",
            "particle shape",
            "fraction by count",
        )
        .series_xy("requested", &idx, &req)
        .series_xy(format!("sampled ({} clumps)", rep.count), &idx, &got)
        .y_range(0.0, 1.0),
    )?;
    // Figure 21: each shape's size distribution over the sieves, requested against achieved
    let mut fig21 = LinePlot::new(
        "Gravel size distributions (Figure 21): cumulative fraction passing",
        "sieve size (mm)",
        "fraction passing",
    )
    .y_range(0.0, 1.0);
    for t in &rep.templates {
        let mm: Vec<f64> = t.size.at_m.iter().map(|x| x * 1e3).collect();
        fig21 = fig21
            .series_xy(format!("{} requested", t.name), &mm, &t.size.requested_cdf)
            .series_xy(format!("{} sampled", t.name), &mm, &t.size.achieved_cdf);
    }
    exp.write_plot("figure21_sizes.png", &fig21)?;
    let text = serde_json::to_string_pretty(rep).expect("serialisable");
    crate::output::write_atomic(&exp.path("sample_report.json"), |f| {
        f.write_all(text.as_bytes())
    })?;
    exp.record_file("sample_report.json");

    let mut r = exp.report(3);
    r.particles(sample.clumps.iter().map(|c| c.properties.radii.len()).sum());
    r.parameter("count", count as f64)
        .parameter("gravel_density_kg_per_m3", cli.density)
        .parameter("corn_density_kg_per_m3", CORN_DENSITY)
        .parameter("corn_depth_m", 1.0)
        .parameter_serialized("container_m", &size.to_array())?
        .parameter_serialized("gravel_sieves_m", &builtin::GRAVEL_SIEVES)?
        .parameter_serialized("gravel_passing", &builtin::GRAVEL_PASSING)?
        .parameter_serialized("gravel_shape_fractions", &builtin::GRAVEL_FRACTIONS)?;
    template_metrics(&mut r, "corn", &corn, &corn_p, 1.0)?;
    for (t, p) in gravel.iter().zip(&gp) {
        template_metrics(&mut r, t.name(), t, p, 1.0)?;
    }
    r.metric("sample_clumps", rep.count as f64)
        .metric("sample_mass_kg", rep.mass_kg)
        .metric("sample_volume_m3", rep.volume_m3)
        .metric("sample_solid_fraction", rep.solid_fraction)
        .metric_array(
            "sample_mean_principal_inertia_kg_m2",
            &rep.mean_principal_inertia_kg_m2,
        )
        .metric(
            "sample_mean_aspect_length_width",
            rep.mean_aspect_length_width,
        )
        .metric_array(
            "shape_fraction_requested",
            &rep.templates
                .iter()
                .map(|t| t.requested_fraction)
                .collect::<Vec<_>>(),
        )
        .metric_array(
            "shape_fraction_achieved",
            &rep.templates
                .iter()
                .map(|t| t.achieved_fraction)
                .collect::<Vec<_>>(),
        )
        .metric("shape_chi_square", rep.shape_chi_square)
        .metric(
            "shape_chi_square_critical_95",
            rep.shape_chi_square_critical_95,
        )
        .metric_array(
            "size_ks_statistic",
            &rep.templates
                .iter()
                .map(|t| t.size.ks_statistic)
                .collect::<Vec<_>>(),
        )
        .metric_array(
            "size_ks_critical_95",
            &rep.templates
                .iter()
                .map(|t| t.size.ks_critical_95)
                .collect::<Vec<_>>(),
        );
    for t in &rep.templates {
        r.metric(
            &format!("{}_fraction_achieved", t.name),
            t.achieved_fraction,
        );
        r.add_reference(
            &format!("{}_fraction_achieved", t.name),
            t.requested_fraction,
            "requested shape fraction (stand-in for Coetzee & Els 2009, Figure 20)",
        )?;
    }
    let r_s = builtin::GRAVEL_RADIUS;
    r.add_reference(
        "gravel_sphere_mass_kg",
        cli.density * 4.0 / 3.0 * std::f64::consts::PI * r_s.powi(3),
        "analytic: sphere mass 4/3 pi r^3 rho",
    )?;
    Ok(r)
}
