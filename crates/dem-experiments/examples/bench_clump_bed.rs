//! `bench_clump_bed`: the speed of a settled bed of gravel clumps beside a bed of plain spheres
//! of the same sphere count (issue 7, item 4), in the harness of `bench_settled_bed`: the same
//! world (`dem::bench_scene::settled_bed_world`: the LAMMPS `gran/hooke/history` law of the peer
//! benchmark, density 2500 kg/m^3, dt 1e-5 s, skin 0.8 mm, a box of flat walls), timed the same
//! way (warm-up steps, then timed steps).
//!
//! The grains: the four gravel shapes of Coetzee & Els 2009 in their count fractions with the
//! sieve distribution 9.5-37.5 mm (`dem_clump::builtin::gravel_distribution`), every size
//! multiplied by `--scale` (default 0.4: sieve sizes 3.8-15 mm; the law's stiffness was set
//! for 4 mm spheres, and at this scale the benchmark's 1e-5 s step is 0.28 of the stable limit
//! of the smallest clump's contact mass, 0.73 at the scale 0.21 of 4 mm members); `--shape sphere` takes the sphere shape alone with
//! the same sizes, added as plain spheres (`World::add_ball`, not clumps of one). Clumps are drawn until their member spheres reach `--spheres` (the count of
//! clumps is `--spheres` over the mean members per clump, 3.1 for gravel), placed loose in a
//! column over a box as deep as the peer beds would be for that many spheres, and settled (with
//! `--damping` local damping and the time step `--settle-dt`, both back to the benchmark's
//! before timing) until no clump moves faster than `--settle-speed`.
//!
//! `particle_steps_per_s` counts member spheres (particles x timed steps / s), as
//! `bench_settled_bed` counts spheres; `clump_steps_per_s` counts clumps (a free sphere is a
//! clump of one).

use clap::Parser;
use dem::bench_scene::{settled_bed_world, BENCH_DENSITY, BENCH_DT};
use dem::dem_clump::generate::{generate, Container, SampleSettings, SampleTarget};
use dem::prelude::LocalDamping;
use dem_core::{DVec3, MaterialId};
use dem_experiments::bench_beds::{
    gravel_shapes, mean_members, peak_rss_bytes, process_cpu_seconds, PEER_ASPECT,
};
use dem_experiments::lab::max_speed;
use dem_experiments::prelude::*;
use std::time::Instant;

/// The clump-bed speed benchmark.
#[derive(Parser)]
#[command(version)]
struct Cli {
    #[command(flatten)]
    common: CommonArgs,
    /// `gravel` (the four shapes) or `sphere` (the sphere shape alone, same sizes).
    #[arg(long, default_value = "gravel")]
    shape: String,
    /// Member spheres wanted (the clump count is this over the mean members per clump).
    #[arg(long, default_value_t = 20_000, value_parser = parse_count)]
    spheres: usize,
    /// Factor on the paper's gravel sieve sizes.
    #[arg(long, default_value_t = 0.4, value_parser = parse_positive)]
    scale: f64,
    /// Box footprint `LX,LY` (m); default: Lx = 2.5 Ly (as the peer beds), the floor area
    /// such that the clumps' sieve-size cubes at a solid fraction of 0.5 are `--depth` deep.
    #[arg(long = "box")]
    box_: Option<String>,
    /// Nominal bed depth for the default box, m (the peer beds are 0.068 m deep).
    #[arg(long, default_value_t = 0.06, value_parser = parse_positive)]
    depth: f64,
    /// Time step of the settle, s (the timing uses the benchmark's 1e-5 s).
    #[arg(long, default_value_t = 1.0e-5, value_parser = parse_positive)]
    settle_dt: f64,
    /// Local damping during the settle, in [0, 1) (none while timing).
    #[arg(long, default_value_t = 0.3)]
    damping: f64,
    /// Settled when no clump or free sphere moves faster than this, m/s.
    #[arg(long, default_value_t = 0.02, value_parser = parse_positive)]
    settle_speed: f64,
    /// Give up settling after this long (simulated), s; the timing runs anyway and the report
    /// says `settled` 0.
    #[arg(long, default_value_t = 1.0, value_parser = parse_positive)]
    max_settle_time: f64,
    /// Steps run before timing (after the settle).
    #[arg(long, default_value_t = 1000)]
    warmup: u64,
    /// Steps timed.
    #[arg(long, default_value_t = 5000)]
    steps: u64,
}

fn main() {
    let cli: Cli = parse_or_exit();
    run_main("bench_clump_bed", &cli.common, |exp| {
        exp.common().refuse_checkpoints(
            "bench_clump_bed times a fixed number of steps: a resumed benchmark would time nothing",
        )?;
        let spheres_only = match cli.shape.as_str() {
            "gravel" => false,
            "sphere" => true,
            other => {
                return Err(ExperimentError::bad_flag(
                    "--shape",
                    other,
                    "expected gravel or sphere",
                ))
            }
        };
        positive_count("--steps", cli.steps)?;
        let damping = LocalDamping::new(cli.damping)
            .map_err(|e| ExperimentError::bad_flag("--damping", cli.damping, e.to_string()))?;
        let shapes = gravel_shapes(cli.scale, spheres_only)?;
        let members = mean_members(&shapes);
        let clumps_wanted = ((cli.spheres as f64 / members).round() as usize).max(1);
        let size = &shapes.entries[0].size;
        let mean_cube = (0..100)
            .map(|k| size.quantile((k as f64 + 0.5) / 100.0).powi(3))
            .sum::<f64>()
            / 100.0;
        let (lx, ly) = match &cli.box_ {
            Some(s) => {
                let v = vector("--box", s, 2)?;
                (positive("--box", v[0])?, positive("--box", v[1])?)
            }
            None => {
                let area = clumps_wanted as f64 * mean_cube / (0.5 * cli.depth);
                let ly = (area / PEER_ASPECT).sqrt();
                (PEER_ASPECT * ly, ly)
            }
        };
        // a loose column: the clumps' sieve-size cubes fill an eighth of it (random placement
        // runs out of room near a tenth of solids for these shapes)
        let height =
            (clumps_wanted as f64 * mean_cube / (lx * ly) / 0.125).max(4.0 * size.max_size());
        let mut set = SampleSettings::new(BENCH_DENSITY);
        set.seed = exp.common().seed;
        set.max_attempts = 20_000;
        let t_fill = Instant::now();
        let region = Container::Box {
            min: DVec3::new(0.0, 0.0, 0.0),
            max: DVec3::new(lx, ly, height),
        };
        let sample = generate(&shapes, &region, SampleTarget::Count(clumps_wanted), &set)
            .map_err(|e| ExperimentError::impossible(format!("filling the box: {e}")))?;
        let mut world = settled_bed_world(&[], lx, ly).run_failed("building the scene")?;
        if spheres_only {
            // plain spheres, not clumps of one (a clump of one is a rigid body with a member)
            for c in &sample.clumps {
                let x = c.member_centres()[0];
                world
                    .add_ball(x, DVec3::ZERO, c.properties.radii[0], MaterialId(0))
                    .run_failed("adding the spheres")?;
            }
        } else {
            world
                .add_sample(&sample, MaterialId(0))
                .run_failed("adding the clumps")?;
        }
        let fill_s = t_fill.elapsed().as_secs_f64();
        let n = world.particles.len();
        let n_clumps = sample.clumps.len();
        drop(sample);

        // settle
        world.set_local_damping(Some(damping));
        world
            .set_dt(cli.settle_dt)
            .map_err(|e| ExperimentError::bad_flag("--settle-dt", cli.settle_dt, e.to_string()))?;
        let min_time = (2.0 * height / ((1.0 - cli.damping) * 9.81)).sqrt();
        let progress = exp.progress(cli.warmup + cli.steps, "settling");
        let t_settle = Instant::now();
        let mut settled = false;
        let mut vmax;
        loop {
            world.run(200).run_failed("settling")?;
            vmax = max_speed(&world);
            if !vmax.is_finite() {
                return Err(ExperimentError::run_failed(
                    "non-finite speed while settling",
                ));
            }
            let t = world.time();
            if t >= min_time && vmax < cli.settle_speed {
                settled = true;
                break;
            }
            if t >= cli.max_settle_time {
                break;
            }
        }
        let settle_steps = world.steps();
        let settle_s = t_settle.elapsed().as_secs_f64();
        let settle_time = world.time();
        world.set_local_damping(None);
        world
            .set_dt(BENCH_DT)
            .run_failed("the benchmark time step")?;

        // time, as bench_settled_bed
        let mut done = 0;
        while done < cli.warmup {
            let k = (cli.warmup - done).min(100);
            world.run(k).run_failed("warm-up")?;
            done += k;
            progress.set_position(done);
        }
        let rebuilds_before = world.neighbor_rebuilds();
        let cpu0 = process_cpu_seconds();
        let mut timed = 0.0;
        let mut done = 0;
        while done < cli.steps {
            let k = (cli.steps - done).min(100);
            let t0 = Instant::now();
            world.run(k).run_failed("timed run")?;
            timed += t0.elapsed().as_secs_f64();
            done += k;
            progress.set_position(cli.warmup + done);
        }
        let timed_cpu = cpu0.zip(process_cpu_seconds()).map(|(a, b)| b - a);
        progress.finish();
        let ke = world.particles.kinetic_energy_translational()
            + world.particles.kinetic_energy_rotational();
        let top = world
            .particles
            .position
            .iter()
            .zip(&world.particles.radius)
            .map(|(x, r)| x.z + r)
            .fold(0.0, f64::max);
        let mut report = exp.report(3);
        report
            .particles(n)
            .stepping(cli.warmup + cli.steps, BENCH_DT);
        report
            .metric("particle_steps_per_s", n as f64 * cli.steps as f64 / timed)
            .metric(
                "clump_steps_per_s",
                n_clumps as f64 * cli.steps as f64 / timed,
            )
            .metric("seconds_per_step", timed / cli.steps as f64)
            .metric("clumps", n_clumps as f64)
            .metric("member_spheres", n as f64)
            .metric("contacts_per_particle", world.coordination_number())
            .metric("kinetic_energy_j", ke)
            .metric("neighbor_rebuilds", world.neighbor_rebuilds() as f64)
            .metric(
                "timed_neighbor_rebuilds",
                (world.neighbor_rebuilds() - rebuilds_before) as f64,
            )
            .metric("wall_contacts", world.touching_wall_contacts() as f64)
            .metric("neighbor_pairs", world.neighbor_pairs() as f64)
            .metric("settled", if settled { 1.0 } else { 0.0 })
            .metric("settle_steps", settle_steps as f64)
            .metric("settle_time_s", settle_time)
            .metric("settle_max_speed_m_per_s", vmax)
            .metric("settle_wall_s", settle_s)
            .metric("fill_wall_s", fill_s)
            .metric("bed_height_m", top);
        if let Some(c) = timed_cpu {
            // process CPU time (all threads) of the timed steps: the cost on a loaded machine
            report
                .metric("timed_cpu_s", c)
                .metric("particle_steps_per_cpu_s", n as f64 * cli.steps as f64 / c);
        }
        if let Some(b) = peak_rss_bytes() {
            report
                .metric("peak_rss_bytes", b as f64)
                .metric("bytes_per_particle", b as f64 / n as f64);
        }
        report
            .parameter("shape", cli.shape.as_str())
            .parameter("spheres", cli.spheres)
            .parameter("scale", cli.scale)
            .parameter("box_m", serde_json::json!([lx, ly]))
            .parameter("depth_m", cli.depth)
            .parameter("fill_height_m", height)
            .parameter("settle_dt_s", cli.settle_dt)
            .parameter("local_damping_settle", cli.damping)
            .parameter("settle_speed_m_per_s", cli.settle_speed)
            .parameter("max_settle_time_s", cli.max_settle_time)
            .parameter("warmup", cli.warmup)
            .parameter("steps", cli.steps)
            .parameter("dt_s", BENCH_DT)
            .parameter("timed_wall_seconds", timed);
        Ok(report)
    })
}
