//! `bench_settled_bed`: the speed benchmark of `shared/CONTRACT.md` on the scene of
//! `shared/peer-bench/README.md` (a settled bed of 4 mm spheres in a box of flat walls, the
//! LAMMPS `gran/hooke/history` law), timed as LIGGGHTS and LAMMPS time it: warm-up steps, then
//! timed steps, `particle_steps_per_s = N x timed steps / timed wall seconds`.

use clap::Parser;
use dem::bench_scene::{bench_box, read_xyzr, settled_bed_world, BENCH_DT};
use dem_experiments::prelude::*;
use std::path::PathBuf;
use std::time::Instant;

/// The settled-bed speed benchmark.
#[derive(Parser)]
#[command(version)]
struct Cli {
    #[command(flatten)]
    common: CommonArgs,
    /// The bed file (`bed_5000.xyzr`, `bed_20000.xyzr` or `bed_80000.xyzr`); a bare name is
    /// looked up in `../shared/peer-bench/`.
    #[arg(long, default_value = "bed_5000.xyzr")]
    bed: PathBuf,
    /// Steps run before timing.
    #[arg(long, default_value_t = 1000)]
    warmup: u64,
    /// Steps timed.
    #[arg(long, default_value_t = 5000)]
    steps: u64,
    /// The walls `LX,LY` (m); by default from the particle count, as the peer-bench table gives.
    #[arg(long = "box")]
    box_: Option<String>,
}

fn resolve_bed(p: &PathBuf) -> PathBuf {
    if p.exists() || p.components().count() > 1 {
        return p.clone();
    }
    for dir in [
        "../shared/peer-bench",
        "../../shared/peer-bench",
        "shared/peer-bench",
    ] {
        let c = PathBuf::from(dir).join(p);
        if c.exists() {
            return c;
        }
    }
    p.clone()
}

fn main() {
    let cli: Cli = parse_or_exit();
    run_main("bench_settled_bed", &cli.common, |exp| {
        exp.common().refuse_checkpoints(
            "bench_settled_bed times a fixed number of steps: a resumed benchmark would time nothing",
        )?;
        let path = resolve_bed(&cli.bed);
        let bed = read_xyzr(&path)
            .map_err(|e| ExperimentError::bad_flag("--bed", path.display(), e.to_string()))?;
        let (lx, ly) = match &cli.box_ {
            Some(s) => {
                let v = vector("--box", s, 2)?;
                (positive("--box", v[0])?, positive("--box", v[1])?)
            }
            None => bench_box(bed.len()).ok_or_else(|| {
                ExperimentError::impossible(format!(
                    "no box known for a bed of {} particles: give --box LX,LY",
                    bed.len()
                ))
            })?,
        };
        positive_count("--steps", cli.steps)?;
        let mut world = settled_bed_world(&bed, lx, ly).run_failed("building the scene")?;
        let n = world.particles.len();
        let progress = exp.progress(cli.warmup + cli.steps, "stepping");
        // in blocks of 100 steps, so the progress bar moves; `World::run` steps inside the pool
        let mut done = 0;
        while done < cli.warmup {
            let n = (cli.warmup - done).min(100);
            world.run(n).run_failed("warm-up")?;
            done += n;
            progress.set_position(done);
        }
        let rebuilds_before = world.neighbor_rebuilds();
        let t0 = Instant::now();
        let mut done = 0;
        while done < cli.steps {
            let n = (cli.steps - done).min(100);
            world.run(n).run_failed("timed run")?;
            done += n;
            progress.set_position(cli.warmup + done);
        }
        let timed = t0.elapsed().as_secs_f64();
        progress.finish();
        let ke = world.particles.kinetic_energy_translational()
            + world.particles.kinetic_energy_rotational();
        let mut report = exp.report(3);
        report
            .particles(n)
            .stepping(cli.warmup + cli.steps, BENCH_DT);
        report
            .metric("particle_steps_per_s", n as f64 * cli.steps as f64 / timed)
            .metric("seconds_per_step", timed / cli.steps as f64)
            .metric("contacts_per_particle", world.coordination_number())
            .metric("kinetic_energy_j", ke)
            .metric("neighbor_rebuilds", world.neighbor_rebuilds() as f64)
            .metric(
                "timed_neighbor_rebuilds",
                (world.neighbor_rebuilds() - rebuilds_before) as f64,
            )
            .metric("wall_contacts", world.touching_wall_contacts() as f64)
            .metric("neighbor_pairs", world.neighbor_pairs() as f64);
        // contacts per particle of the same bed and law in the peers (peer-bench README table)
        let peer = match n {
            5000 => Some((4.21, 4.22)),
            20000 => Some((4.37, 4.37)),
            80000 => Some((4.42, 4.43)),
            _ => None,
        };
        if let Some((lammps, liggghts)) = peer {
            report.add_reference(
                "contacts_per_particle",
                lammps,
                "shared/peer-bench/README.md: LAMMPS gran/hooke/history, same bed and law",
            )?;
            report.add_reference(
                "contacts_per_particle",
                liggghts,
                "shared/peer-bench/README.md: LIGGGHTS 3.8 hooke/stiffness, same bed and law",
            )?;
        }
        report
            .parameter("bed", path.display().to_string())
            .parameter("box_m", serde_json::json!([lx, ly]))
            .parameter("warmup", cli.warmup)
            .parameter("steps", cli.steps)
            .parameter("dt_s", BENCH_DT)
            .parameter("timed_wall_seconds", timed);
        Ok(report)
    })
}
