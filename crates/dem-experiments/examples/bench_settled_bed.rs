//! `bench_settled_bed`: the speed benchmark of `shared/CONTRACT.md` on the scene of
//! `shared/peer-bench/README.md` (a settled bed of 4 mm spheres in a box of flat walls, the
//! LAMMPS `gran/hooke/history` law), timed as LIGGGHTS and LAMMPS time it: warm-up steps, then
//! timed steps, `particle_steps_per_s = N x timed steps / timed wall seconds`.
//!
//! Also times a bed made by `bench_make_bed` (its box read from the file's `# box LX LY` line)
//! and, with `--bucket-speed`, the bed under a moving mesh (issue 7, item 4): the dragline
//! digging bucket (`dem_walls::bucket::dragline_bucket_3d_digging`, 560 triangles) scaled by
//! `--bucket-scale`, driven at a constant velocity along +x through the bed's surface: it starts
//! buried, the teeth's tips at the middle of the box and `--bucket-depth` below the highest
//! sphere's top, the spheres that would touch its triangles (within 0.1 mm) removed from the bed
//! (`spheres_removed_for_the_mesh`; N in the report counts the rest), those inside kept.

use clap::Parser;
use dem::bench_scene::{bench_box, read_xyzr, settled_bed_world, BENCH_DT};
use dem::dem_walls::bucket::{
    dragline_bucket_3d_digging, DraglineLip, BUCKET_3D_LENGTH, BUCKET_3D_WIDTH,
};
use dem::dem_walls::{MeshScratch, MeshWall};
use dem_core::{DQuat, DVec3, MaterialId, D3};
use dem_experiments::bench_beds::{box_header, peak_rss_bytes, process_cpu_seconds};
use dem_experiments::prelude::*;
use std::path::PathBuf;
use std::sync::Arc;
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
    /// Drive the bucket mesh through the bed at this speed along +x, m/s; without it, no mesh.
    #[arg(long, value_parser = parse_positive)]
    bucket_speed: Option<f64>,
    /// Size of the bucket mesh relative to the 1:18 model bucket (300 mm wide).
    #[arg(long, default_value_t = 0.5, value_parser = parse_positive)]
    bucket_scale: f64,
    /// Depth of the bucket's lowest point (the teeth's tips) below the highest sphere's top, m.
    #[arg(long, default_value_t = 0.03, value_parser = parse_positive)]
    bucket_depth: f64,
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
            None => match box_header(&path)? {
                Some(b) => b,
                None => bench_box(bed.len()).ok_or_else(|| {
                    ExperimentError::impossible(format!(
                        "no box known for a bed of {} particles: give --box LX,LY",
                        bed.len()
                    ))
                })?,
            },
        };
        positive_count("--steps", cli.steps)?;
        let (mut triangles, mut carved) = (0, 0);
        let mut mesh = None;
        let bed = match cli.bucket_speed {
            Some(v) => {
                let (m, kept) = bucket(&bed, lx, ly, v, cli.bucket_scale, cli.bucket_depth)?;
                triangles = m.geometry.elements().len();
                carved = bed.len() - kept.len();
                mesh = Some(m);
                kept
            }
            None => bed,
        };
        let mut world = settled_bed_world(&bed, lx, ly).run_failed("building the scene")?;
        if let Some(m) = mesh {
            world.add_mesh_wall(m).run_failed("bucket wall")?;
        }
        drop(bed);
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
        let tests_before = world.displacement_tests();
        // mesh contacts after each block of 100 timed steps (read between blocks, not timed)
        let mut mesh_contacts = Vec::new();
        let cpu0 = process_cpu_seconds();
        let mut timed = 0.0;
        let mut done = 0;
        while done < cli.steps {
            let n = (cli.steps - done).min(100);
            let t0 = Instant::now();
            world.run(n).run_failed("timed run")?;
            timed += t0.elapsed().as_secs_f64();
            done += n;
            progress.set_position(cli.warmup + done);
            if let Some(m) = world.mesh_walls().first() {
                mesh_contacts.push(m.contacts as f64);
            }
        }
        let timed_cpu = cpu0.zip(process_cpu_seconds()).map(|(a, b)| b - a);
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
            // steps of the timed run whose kick-drift read the neighbour list's reference
            // positions (`World::displacement_tests`; the first of every 100-step `run` does)
            .metric(
                "timed_displacement_tests",
                (world.displacement_tests() - tests_before) as f64,
            )
            .metric("wall_contacts", world.touching_wall_contacts() as f64)
            .metric("neighbor_pairs", world.neighbor_pairs() as f64);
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
        if !mesh_contacts.is_empty() {
            let mean = mesh_contacts.iter().sum::<f64>() / mesh_contacts.len() as f64;
            report
                .metric("mesh_triangles", triangles as f64)
                .metric("spheres_removed_for_the_mesh", carved as f64)
                .metric("mesh_contacts_mean", mean)
                .metric_array("mesh_contacts_per_100_steps", &mesh_contacts);
        }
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
        if let Some(v) = cli.bucket_speed {
            report
                .parameter("bucket_speed_m_per_s", v)
                .parameter("bucket_scale", cli.bucket_scale)
                .parameter("bucket_depth_m", cli.bucket_depth);
        }
        Ok(report)
    })
}

/// Spheres: centre (m) and radius (m).
type Bed = Vec<(DVec3, f64)>;

/// The bucket mesh wall (see the module docs) and the bed without the spheres that would
/// touch it (within 0.1 mm) at the start.
fn bucket(
    bed: &[(DVec3, f64)],
    lx: f64,
    ly: f64,
    speed: f64,
    scale: f64,
    depth: f64,
) -> Result<(MeshWall<D3>, Bed), ExperimentError> {
    let (width, length) = (BUCKET_3D_WIDTH * scale, BUCKET_3D_LENGTH * scale);
    let lip = DraglineLip::default();
    // the bucket frame: x forward, z up, the floor's front edge at the origin; the teeth's tips
    // at the middle of the box, the lowest point `depth` below the bed's top
    let front = 0.5 * lx - lip.reach() * scale;
    if width >= ly || front - length <= 0.0 {
        return Err(ExperimentError::impossible(format!(
            "the bucket ({length} m long and {width} m wide at --bucket-scale {scale}) does not \
             fit in the box {lx} m x {ly} m with its teeth at the middle"
        )));
    }
    let geometry = dragline_bucket_3d_digging(lip)
        .and_then(|g| g.map_vertices(|v| v * scale))
        .map_err(|e| ExperimentError::impossible(format!("bucket mesh: {e}")))?;
    let top = bed
        .iter()
        .map(|(x, r)| x.z + r)
        .fold(f64::NEG_INFINITY, f64::max);
    let position = DVec3::new(front, 0.5 * ly, top - depth + lip.drop() * scale);
    let geometry = Arc::new(geometry);
    let mesh = MeshWall::<D3>::new(geometry.clone(), MaterialId(0))
        .and_then(|m| m.with_pose(position, DQuat::IDENTITY))
        .and_then(|m| m.with_motion(DVec3::X * speed, DVec3::ZERO))
        .map_err(|e| ExperimentError::impossible(format!("bucket wall: {e}")))?;
    let (mut cands, mut scratch, mut out) = (Vec::new(), MeshScratch::default(), Vec::new());
    let kept = bed
        .iter()
        .copied()
        .filter(|&(x, r)| {
            let local = mesh.to_local(x);
            let reach = r + 1e-4;
            cands.clear();
            out.clear();
            geometry.candidates(local, reach, &mut cands);
            geometry.contacts(local, reach, &cands, &mut scratch, &mut out);
            out.is_empty()
        })
        .collect();
    Ok((mesh, kept))
}
