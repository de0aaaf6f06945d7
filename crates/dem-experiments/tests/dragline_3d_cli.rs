//! The `dragline_3d` program's body, run through the library as the example's `main` runs it, on a tiny
//! bed (600 x 340 mm, 60 mm deep, grains at twice their sieve sizes: about a hundred clumps) and a
//! 40 mm drag at 500 mm/s, so it takes seconds in the dev profile: the contract's metrics and files are
//! there, the ropes pull, the body's momentum balance closes, the bed carries the bucket, the bucket stays
//! in the bed; wrong flags exit 2, a drag that does not fit the bed exits 1.

use dem_experiments::cli::{clap_exit_code, try_parse_from};
use dem_experiments::dragline_3d::{run_dragline_3d, Dragline3dCli, NAME};
use dem_experiments::{run, ExperimentError, Metric, Report};
mod common;
use common::array_metric as arr;

const TINY: [&str; 14] = [
    "--bed-length-mm",
    "600",
    "--bed-width-mm",
    "340",
    "--bed-depth-mm",
    "60",
    "--drag-mm",
    "40",
    "--grain-scale",
    "2",
    "--sample-mm",
    "4",
    "--rope-speed-mm-s",
    "500",
];

fn go(name: &str, extra: &[&str]) -> Result<Report, ExperimentError> {
    // TINY's flags, less those `extra` sets again
    let args = common::merged_flags(&TINY, extra);
    let cli: Dragline3dCli =
        try_parse_from(common::quick_args("dragline_3d", name, &args)).expect("valid flags");
    run(NAME, &cli.common, |exp| run_dragline_3d(exp, &cli)).map(|p| Report::read(p).unwrap())
}

fn num(r: &Report, m: &str) -> f64 {
    r.metric_number(m)
        .unwrap_or_else(|| panic!("metric {m} missing"))
}

/// The tiny drag. Bounds, each with its source:
/// - ropes are tension only (machines.rs): every sampled drag force is >= 0, and they pull the bucket
///   forward on average (mean rope force along x > 0) against the bed, which holds it back (mean contact
///   force along x < 0);
/// - velocity Verlet's update of the body, `m dv = dt (F_0/2 + F_1 + ... + F_N/2)` with F = ropes +
///   contacts + weight: the mean forces over the drag equal the momentum change over its duration to
///   rounding (1e-9 of the forces);
/// - the bed carries the bucket: the ropes run down to a fairlead at the bed's level, so their vertical
///   force is downward, and the grains' mean vertical force is the weight less the ropes' vertical force plus
///   the vertical momentum rate (the identity above); the bucket starts at rest 1 mm above the grains, so it
///   cannot have a mean downward acceleration of more than 0.2 g without falling through the bed: the
///   rate is above -0.2 of the weight and the support above 0.8 of it (the rate is upward, +34 N here, as
///   the digging bucket starts to tip forward over its teeth, which lifts its centre of mass);
/// - the payload stays 0 in this 40 mm drag (the quick runs gather grains only after 0.2 m), so its
///   growth is not asserted here;
/// - the bucket never goes through the bed's floor (the lowest vertex stays above it); the drag stops at
///   the first sample past the 40 mm of lip travel, with the rope reeled in within 10 mm of the travel
///   (the ropes' stretch, T / (2 k) < 5 mm for T < 200 N at 2e4 N/m, and one 4 mm sample);
/// - the payload is between 0 and the bucket's volume of solid grains (0.3 x 0.3 x 0.175 m x 1518 kg/m^3).
#[test]
fn tiny_drag_writes_the_contract_and_balances_momentum() {
    let r = go("tiny", &[]).expect("the run succeeds");
    assert_eq!((r.experiment.as_str(), r.dim), ("dragline_3d", 3));
    assert!(
        r.particles > 100 && r.steps > 0 && r.dt_s > 0.0,
        "{} particles",
        r.particles
    );
    let d = arr(&r, "drag_distance_m");
    let f = arr(&r, "drag_force_n");
    let p = arr(&r, "pitch_deg");
    let m = arr(&r, "payload_kg");
    assert!(d.len() > 5 && [f.len(), p.len(), m.len()].iter().all(|&n| n == d.len()));
    assert!(f.iter().all(|&x| x >= 0.0), "tension only: {f:?}");
    assert!(
        p.iter().all(|x| x.is_finite()) && p[0] == 0.0,
        "flat start: {p:?}"
    );
    let (rope_x, contact_x) = (
        num(&r, "mean_rope_force_x_n"),
        num(&r, "mean_contact_force_x_n"),
    );
    assert!(rope_x > 0.0 && contact_x < 0.0, "{rope_x} {contact_x}");
    let scale = rope_x.abs() + contact_x.abs();
    let rate_x = num(&r, "momentum_rate_x_n");
    assert!(
        (rope_x + contact_x - rate_x).abs() < 1e-9 * scale,
        "x: {rope_x} + {contact_x} vs {rate_x}"
    );
    let w = num(&r, "bucket_weight_n");
    let (rope_z, contact_z) = (
        num(&r, "mean_rope_force_z_n"),
        num(&r, "mean_contact_force_z_n"),
    );
    let rate_z = num(&r, "momentum_rate_z_n");
    assert!(
        (rope_z + contact_z - w - rate_z).abs() < 1e-9 * (w + contact_z.abs()),
        "z: {rope_z} + {contact_z} - {w} vs {rate_z}"
    );
    // the ropes run down to the fairlead at the bed's level (tension only): they pull the bucket down,
    // so only the grains hold it up
    assert!(rope_z < 0.0, "ropes pull down: {rope_z}");
    assert!(
        contact_z > 0.8 * w && rate_z > -0.2 * w,
        "support {contact_z} vs weight {w}, rate {rate_z}"
    );
    assert!(num(&r, "min_floor_clearance_m") > 0.0);
    // the grains' contacts (springs, no dashpot) only push: the end wall's load is outward, and finite
    let end = num(&r, "end_wall_force_final_n");
    assert!(end.is_finite() && end >= 0.0, "end wall {end}");
    // the drag stops at the first sample where the lip has travelled the 40 mm; the rope reeled in by
    // then is that travel plus the two ropes' stretch, T / (2 k) with T the last sample's tension
    // (the start's 30 N, 0.75 mm, and the last sample's rise in T are within 2 mm), plus the hitch's
    // move against the lip as the bucket pitches, at most hitch height x |sin pitch|
    let n = d.len();
    assert!(
        d[n - 1] >= 0.04 && d[n - 2] < 0.04 && num(&r, "drag_distance_reached") == 1.0,
        "drag {:?}",
        &d[n - 2..]
    );
    let rope = arr(&r, "rope_in_m");
    assert_eq!(rope.len(), n);
    assert_eq!(rope[n - 1], num(&r, "rope_in_final_m"));
    let param = |k: &str| r.parameters.get(k).and_then(|v| v.as_f64()).unwrap();
    let stretch = f[n - 1] / (2.0 * param("rope_stiffness_n_per_m"));
    let hitch = param("hitch_height_m");
    let slack = hitch * p[n - 1].to_radians().sin().abs() + 0.002;
    assert!(
        (rope[n - 1] - d[n - 1] - stretch).abs() < slack,
        "rope {} for travel {} and stretch {stretch} (slack {slack})",
        rope[n - 1],
        d[n - 1]
    );
    let solid = 0.3 * 0.3 * 0.175 * 1518.0;
    assert!(
        m.iter().all(|&x| (0.0..=solid).contains(&x)),
        "payload {m:?}"
    );
    // the drag is shorter than 0.3 m: the metrics at 0.3 and 1 m are null and have no reference
    assert!(matches!(
        r.get_metric("pitch_at_0_3m_deg"),
        Some(Metric::Null)
    ));
    assert!(r.references.is_empty());
    for file in [
        "dragline.csv",
        "pitch.png",
        "drag_force.png",
        "payload.png",
        "vtk/dragline.pvd",
    ] {
        assert!(r.files.iter().any(|x| x == file), "{file}");
    }
}

/// Values wrong on their own exit 2 naming the flag; a drag that does not fit the bed exits 1; a file given
/// to `--resume` that is no checkpoint exits 2 naming the flag.
#[test]
fn bad_flags_exit_2_and_impossible_inputs_exit_1() {
    for (flag, value) in [
        ("--drag-damping", "1.5"),
        ("--bucket-mass-kg", "-1"),
        ("--hitch-height-mm", "200"),
        ("--lip-attack-deg", "70"),
        ("--winch-ramp-s", "-0.1"),
        ("--dim", "2"),
    ] {
        let e = match try_parse_from::<Dragline3dCli, _, _>(["dragline_3d", flag, value]) {
            Err(e) => {
                assert_eq!(clap_exit_code(&e), 2, "{flag} {value}");
                e.to_string()
            }
            Ok(cli) => {
                let e = run(NAME, &cli.common, |exp| run_dragline_3d(exp, &cli)).unwrap_err();
                assert_eq!(e.exit_code(), 2, "{flag} {value}: {e}");
                e.to_string()
            }
        };
        assert!(e.contains(flag) && e.contains(value), "{e}");
    }
    let e = go("past", &["--drag-mm", "200"]).unwrap_err();
    assert_eq!(e.exit_code(), 1, "{e}");
    assert!(e.to_string().contains("bed length"), "{e}");
    let ckpt = common::scratch("dragline_3d-cli-bad.ckpt");
    std::fs::write(&ckpt, b"not a checkpoint").unwrap();
    let e = go("resume", &["--resume", ckpt.to_str().unwrap()]).unwrap_err();
    let _ = std::fs::remove_file(&ckpt);
    assert_eq!(e.exit_code(), 2, "{e}");
    assert!(e.to_string().contains("--resume"), "{e}");
}

/// The tiny drag (0.18 s: the 0.2 s winch ramp, then 40 mm of rope at 500 mm/s) with `--checkpoint-every
/// 0.05`, then `--resume` from its middle checkpoint (the scene is rebuilt with its bucket and ropes, not
/// refilled): the metrics (series, momentum sums, start peak, roll and yaw, clearance), the step count and
/// `dragline.csv` are the same bits as the run that wrote it, and the resumed `vtk/dragline.pvd` lists the
/// same frames, each of which is on disk. A resume with another flag is refused (exit 2).
#[test]
fn resumed_drag_gives_the_same_bits() {
    let full = go("ckpt-full", &["--checkpoint-every", "0.05"]).expect("the run succeeds");
    let middle = common::out_dir("dragline_3d", "ckpt-full").join(common::middle_checkpoint(&full));
    // the checkpoint's key holds the scene and material the flags resolved to, not only the flags
    let bytes = std::fs::read(&middle).unwrap();
    assert!(
        common::contains(&bytes, b"DraglineSpec {") && common::contains(&bytes, b"BulkMaterial {")
    );
    let resumed =
        go("ckpt-resumed", &["--resume", middle.to_str().unwrap()]).expect("the resume succeeds");
    assert_eq!(full.metrics, resumed.metrics);
    assert_eq!(full.steps, resumed.steps);
    let dir = |d: &str| common::out_dir("dragline_3d", d);
    let read = |d: &str, f: &str| std::fs::read(dir(d).join(f)).unwrap();
    for f in ["dragline.csv", "vtk/dragline.pvd", "vtk/dragline_walls.pvd"] {
        assert_eq!(read("ckpt-full", f), read("ckpt-resumed", f), "{f}");
    }
    common::assert_pvd_frames_on_disk(&dir("ckpt-resumed"), "dragline");
    let e = go(
        "ckpt-other",
        &[
            "--resume",
            middle.to_str().unwrap(),
            "--winch-ramp-s",
            "0.1",
        ],
    )
    .unwrap_err();
    assert_eq!(e.exit_code(), 2, "{e}");
    assert!(e.to_string().contains("--resume"), "{e}");
}

/// Ropes of 1 N/m cannot pull the 8 kg bucket through the bed (60 mm of rope is 0.06 N of tension):
/// the lip does not travel the 40 mm, so the drag stops at the rope cap, 1.5 x 40 = 60 mm of rope
/// (within one 4 mm sample), reports `drag_distance_reached` 0, and still writes the report.
#[test]
fn a_bucket_held_back_stops_at_the_rope_cap() {
    let r = go("held", &["--rope-stiffness-n-per-m", "1"]).expect("the run succeeds");
    let d = arr(&r, "drag_distance_m");
    assert!(d.iter().all(|&x| x < 0.04), "travel {d:?}");
    assert_eq!(num(&r, "drag_distance_reached"), 0.0);
    let rope = num(&r, "rope_in_final_m");
    assert!(
        (0.06..0.06 + 0.004 + 1e-9).contains(&rope),
        "rope reeled in {rope}"
    );
}
