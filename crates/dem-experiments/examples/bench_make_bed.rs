//! `bench_make_bed`: makes a settled bed of `--n` spheres of the peer benchmark scene
//! (`shared/peer-bench/README.md`: 4 mm spheres, the LAMMPS `gran/hooke/history` law, a box of
//! flat walls) by our own fill and settle, and saves it as an `.xyzr` file that
//! `bench_settled_bed --bed FILE` times (issue 7, item 3: the 1,000,000-sphere bed).
//!
//! Fill: [`lattice_bed`], loose (solid fraction 0.38) in a box as deep as the peer beds by
//! default ([`peer_like_box`]). Settle: the benchmark world at `--settle-dt` with PFC local
//! damping `--damping` (neither is used by the timing run, which has the benchmark's 1e-5 s and
//! no local damping), until the root-mean-square speed of the spheres is below `--settle-speed`
//! after at least the time the top layer takes to fall to the floor, or `--max-steps`. The bed
//! is saved at rest (positions only, as the peer beds).
//!
//! With `--tile-from FILE --tiles NX,NY` the fill is NX x NY copies of a bed this program made
//! (its box from the file's `# box` line) side by side in a box NX Lx x NY Ly, spaced by twice
//! the largest overlap of a sphere with a side wall so that no two copies overlap, then settled
//! as above for at least `--min-settle-time`: the copies meet along flat wall layers that no
//! longer hold each other up by wall friction, and left unsettled the seams slump (measured: a
//! 1 x 2 tiling of a settled 20 000 bed, timed as is, lost a fifth of its contacts in 1300 steps
//! while its kinetic energy grew a hundredfold). A large bed for less than a settle from the
//! lattice.

use clap::Parser;
use dem::bench_scene::{read_xyzr, settled_bed_world, BENCH_DT};
use dem::prelude::LocalDamping;
use dem_core::DVec3;
use dem_experiments::bench_beds::{
    box_header, lattice_bed, peak_rss_bytes, peer_like_box, process_cpu_seconds, write_xyzr,
};
use dem_experiments::prelude::*;
use std::path::PathBuf;
use std::time::Instant;

/// Fill and settle a benchmark bed of spheres.
#[derive(Parser)]
#[command(version)]
struct Cli {
    #[command(flatten)]
    common: CommonArgs,
    /// Spheres.
    #[arg(long, default_value_t = 1_000_000, value_parser = parse_count)]
    n: usize,
    /// The walls `LX,LY` (m); by default a box as deep as the peer beds (floor area
    /// 0.968 mm^2 per sphere, Lx = 2.5 Ly).
    #[arg(long = "box")]
    box_: Option<String>,
    /// Time step of the settle, s (the timing run uses the benchmark's 1e-5 s).
    #[arg(long, default_value_t = 2.0e-5, value_parser = parse_positive)]
    settle_dt: f64,
    /// PFC local damping coefficient during the settle, in [0, 1).
    #[arg(long, default_value_t = 0.3)]
    damping: f64,
    /// Settled when the root-mean-square sphere speed is below this, m/s.
    #[arg(long, default_value_t = 2.0e-3, value_parser = parse_positive)]
    settle_speed: f64,
    /// Give up settling after this many steps (the bed is saved anyway; the report says
    /// `settled` 0).
    #[arg(long, default_value_t = 100_000, value_parser = parse_count)]
    max_steps: usize,
    /// Steps between checks of the speed.
    #[arg(long, default_value_t = 200, value_parser = parse_count)]
    check_every: usize,
    /// Where to write the bed; default DIR/bed_N.xyzr.
    #[arg(long)]
    bed_out: Option<PathBuf>,
    /// Tile this bed (made by this program, with a `# box` line) instead of filling and settling.
    #[arg(long, requires = "tiles")]
    tile_from: Option<PathBuf>,
    /// Copies `NX,NY` along x and y for --tile-from.
    #[arg(long, requires = "tile_from")]
    tiles: Option<String>,
    /// Settle at least this long, s (simulated): for --tile-from, where nothing falls, the time
    /// the seams take to close; for the fill, the fall time of the top layer if longer.
    #[arg(long, default_value_t = 0.05, value_parser = parse_non_negative)]
    min_settle_time: f64,
}

/// The bed of the `--tile-from` mode (see the module docs): the spheres, the box `(Lx, Ly)` (m)
/// and the largest overlap of a sphere of the source bed with a side wall (m).
type Tiled = (Vec<(DVec3, f64)>, f64, f64, f64);

fn tile(from: &std::path::Path, tiles: &str) -> Result<Tiled, ExperimentError> {
    let v = vector("--tiles", tiles, 2)?;
    let (nx, ny) = (positive("--tiles", v[0])?, positive("--tiles", v[1])?);
    if nx.fract() != 0.0 || ny.fract() != 0.0 {
        return Err(ExperimentError::bad_flag(
            "--tiles",
            tiles,
            "expected two whole numbers NX,NY",
        ));
    }
    let (lx, ly) = box_header(from)?.ok_or_else(|| {
        ExperimentError::bad_flag(
            "--tile-from",
            from.display(),
            "the file has no `# box LX LY` line",
        )
    })?;
    let bed = read_xyzr(from)
        .map_err(|e| ExperimentError::bad_flag("--tile-from", from.display(), e.to_string()))?;
    let (nx, ny) = (nx as usize, ny as usize);
    // the settled spheres overlap the walls a little (the contact law is soft): the copies are
    // laid at a pitch of the box plus twice the largest overlap, so no two copies overlap
    let over = bed.iter().fold(0.0f64, |m, &(x, r)| {
        m.max(r - x.x)
            .max(x.x + r - lx)
            .max(r - x.y)
            .max(x.y + r - ly)
    });
    let (px, py) = (lx + 2.0 * over, ly + 2.0 * over);
    let mut out = Vec::with_capacity(bed.len() * nx * ny);
    for j in 0..ny {
        for i in 0..nx {
            let shift = DVec3::new(i as f64 * px + over, j as f64 * py + over, 0.0);
            out.extend(bed.iter().map(|&(x, r)| (x + shift, r)));
        }
    }
    Ok((out, nx as f64 * px, ny as f64 * py, over))
}

fn main() {
    let cli: Cli = parse_or_exit();
    run_main("bench_make_bed", &cli.common, |exp| {
        exp.common().refuse_checkpoints(
            "bench_make_bed saves its bed at the end; rerun it to remake the bed",
        )?;
        let damping = LocalDamping::new(cli.damping)
            .map_err(|e| ExperimentError::bad_flag("--damping", cli.damping, e.to_string()))?;
        let radius = 0.002;
        let t_fill = Instant::now();
        let (bed, lx, ly, min_time, over) = match (&cli.tile_from, &cli.tiles) {
            (Some(from), Some(tiles)) => {
                let (bed, lx, ly, over) = tile(from, tiles)?;
                (bed, lx, ly, cli.min_settle_time, Some(over))
            }
            _ => {
                let (lx, ly) = match &cli.box_ {
                    Some(s) => {
                        let v = vector("--box", s, 2)?;
                        (positive("--box", v[0])?, positive("--box", v[1])?)
                    }
                    None => peer_like_box(cli.n),
                };
                let bed = lattice_bed(cli.n, lx, ly, radius, exp.common().seed)?;
                let top = bed.iter().map(|(x, _)| x.z).fold(0.0, f64::max);
                // the top layer's fall to the floor under gravity reduced by the damping (an
                // upper bound)
                let fall = (2.0 * top / ((1.0 - cli.damping) * 9.81)).sqrt();
                (bed, lx, ly, fall.max(cli.min_settle_time), None)
            }
        };
        let fill_s = t_fill.elapsed().as_secs_f64();
        let top = bed.iter().map(|(x, _)| x.z).fold(0.0, f64::max);
        let mut world = settled_bed_world(&bed, lx, ly).run_failed("building the scene")?;
        drop(bed);
        world
            .set_dt(cli.settle_dt)
            .map_err(|e| ExperimentError::bad_flag("--settle-dt", cli.settle_dt, e.to_string()))?;
        world.set_local_damping(Some(damping));
        let n = world.particles.len();
        let mass = world.particles.total_mass();
        let progress = exp.progress(cli.max_steps as u64, "settling");
        let cpu0 = process_cpu_seconds();
        let t0 = Instant::now();
        let (mut steps, mut rms, mut settled) = (0u64, 0.0, false);
        while steps < cli.max_steps as u64 {
            let k = (cli.max_steps as u64 - steps).min(cli.check_every as u64);
            world.run(k).run_failed("settling")?;
            steps += k;
            progress.set_position(steps);
            rms = (2.0 * world.particles.kinetic_energy_translational() / mass).sqrt();
            if !rms.is_finite() {
                return Err(ExperimentError::run_failed(format!(
                    "non-finite kinetic energy after {steps} settling steps"
                )));
            }
            if world.time() >= min_time && rms < cli.settle_speed {
                settled = true;
                break;
            }
        }
        let settle_s = t0.elapsed().as_secs_f64();
        let settle_cpu = cpu0.zip(process_cpu_seconds()).map(|(a, b)| b - a);
        progress.finish();
        let bed: Vec<_> = world
            .particles
            .position
            .iter()
            .copied()
            .zip(world.particles.radius.iter().copied())
            .collect();
        let height = bed.iter().map(|(x, r)| x.z + r).fold(0.0, f64::max);
        let volume: f64 = bed
            .iter()
            .map(|(_, r)| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
            .sum();
        let out = cli
            .bed_out
            .clone()
            .unwrap_or_else(|| exp.out_dir().join(format!("bed_{n}.xyzr")));
        write_xyzr(&out, &bed, lx, ly)?;
        let mut report = exp.report(3);
        report.particles(n).stepping(steps, cli.settle_dt);
        report
            .metric("settled", if settled { 1.0 } else { 0.0 })
            .metric("settle_steps", steps as f64)
            .metric("settle_wall_s", settle_s)
            .metric("fill_wall_s", fill_s)
            .metric(
                "settle_particle_steps_per_s",
                n as f64 * steps as f64 / settle_s,
            )
            .metric("rms_speed_m_per_s", rms)
            .metric("initial_top_m", top + radius)
            .metric("bed_height_m", height)
            // solid volume over box volume up to the highest sphere's top (a lower bound of the
            // bulk's fraction: the rough surface counts as empty)
            .metric("solid_fraction_to_top", volume / (lx * ly * height))
            .metric("contacts_per_particle", world.coordination_number());
        if let Some(c) = settle_cpu {
            report.metric("settle_cpu_s", c).metric(
                "settle_particle_steps_per_cpu_s",
                n as f64 * steps as f64 / c,
            );
        }
        if let Some(b) = peak_rss_bytes() {
            report
                .metric("peak_rss_bytes", b as f64)
                .metric("bytes_per_particle", b as f64 / n as f64);
        }
        report
            .parameter("n", n)
            .parameter("box_m", serde_json::json!([lx, ly]))
            .parameter("radius_m", radius)
            .parameter("settle_dt_s", cli.settle_dt)
            .parameter("bench_dt_s", BENCH_DT)
            .parameter("local_damping", cli.damping)
            .parameter("settle_speed_m_per_s", cli.settle_speed)
            .parameter("min_settle_time_s", min_time)
            .parameter("max_steps", cli.max_steps)
            .parameter("check_every", cli.check_every)
            .parameter("bed_file", out.display().to_string());
        if let (Some(from), Some(tiles), Some(over)) = (&cli.tile_from, &cli.tiles, over) {
            report
                .parameter("tile_from", from.display().to_string())
                .parameter("tiles", tiles.as_str())
                .metric("source_wall_overlap_m", over);
        }
        Ok(report)
    })
}
