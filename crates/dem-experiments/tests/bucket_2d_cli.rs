//! The `bucket_2d` program's body, run through the library as the example's `main` runs it, on a tiny bin
//! (350 mm x 40 mm of corn, about 130 grains) and a 50 mm drag at 100 mm/s, so it takes seconds in the dev
//! profile: the contract's metrics and files are there, the series are consistent, the bucket is carried by
//! the grains (Newton on the body), the payload cannot exceed the bucket's solid capacity; wrong flags exit 2,
//! a drag that does not fit the bin exits 1.

use dem_experiments::bucket_2d::{run_bucket_2d, Bucket2dCli, NAME, PANEL_GAP};
use dem_experiments::cli::{clap_exit_code, try_parse_from};
use dem_experiments::{run, ExperimentError, Report};
mod common;
use common::array_metric as arr;

const TINY: [&str; 10] = [
    "--bed-length-mm",
    "350",
    "--bed-depth-mm",
    "40",
    "--drag-mm",
    "50",
    "--start-mm",
    "220",
    "--sample-mm",
    "2",
];

fn go(name: &str, extra: &[&str]) -> Result<Report, ExperimentError> {
    // TINY's flags, less those `extra` sets again
    let args = common::merged_flags(&TINY, extra);
    let cli: Bucket2dCli =
        try_parse_from(common::quick_args("bucket_2d", name, &args)).expect("valid flags");
    run(NAME, &cli.common, |exp| run_bucket_2d(exp, &cli)).map(|p| Report::read(p).unwrap())
}

/// The tiny drag on a level rig. Bounds, each from the scene's statics:
/// - the bucket's free vertical motion is carried by the grains: over the last samples the particles' force
///   normal to the floor balances the effective weight W = 138.3 N within 10 % (the body's vertical
///   acceleration is small once it rides on the bed; the fluctuation of 2 mm samples is a few percent);
/// - the bucket cannot sink below the bin floor: its floor starts 1 mm over the highest grain under it, so it
///   can go down at most that height;
/// - the payload is at most the bucket's cross-section (200 x 100 mm less the 30 mm chamfer's triangle) times
///   the 200 mm depth times the particle density (a solid block);
/// - the material resists the drag: the mean drag force is positive.
#[test]
fn tiny_drag_writes_the_contract_and_obeys_statics() {
    let r = go("tiny", &[]).expect("the run succeeds");
    assert_eq!((r.experiment.as_str(), r.dim), ("bucket_2d", 2));
    let d = arr(&r, "drag_distance_m");
    let f = arr(&r, "drag_force_n");
    let v = arr(&r, "bucket_vertical_m");
    let p = arr(&r, "payload_kg");
    assert!(d.len() > 20 && [f.len(), v.len(), p.len()].iter().all(|&n| n == d.len()));
    assert!(d.windows(2).all(|w| w[1] > w[0]), "distance grows");
    assert!(
        (d.last().unwrap() - 0.05).abs() < 0.002,
        "drag {:?}",
        d.last()
    );
    let w = r.metric_number("weight_along_free_axis_n").unwrap();
    assert!((w - 138.3).abs() < 1e-9);
    let support = r.metric_number("support_force_final_n").unwrap();
    assert!(
        (support / w - 1.0).abs() < 0.1,
        "support {support} vs weight {w}"
    );
    let surface = r.metric_number("bed_surface_m").unwrap();
    let lowest = v.iter().copied().fold(f64::INFINITY, f64::min);
    assert!(
        lowest < 0.0 && lowest > -(surface + 0.02),
        "lowest {lowest}"
    );
    let density = 855.0;
    let capacity = (0.2 * 0.1 - 0.5 * 0.03 * 0.03) * PANEL_GAP * density;
    assert!(
        p.iter().all(|&m| (0.0..=capacity).contains(&m)),
        "payload {p:?}"
    );
    let mean_force = f[1..].iter().sum::<f64>() / (f.len() - 1) as f64;
    assert!(mean_force > 0.0, "mean drag force {mean_force}");
    for file in [
        "drag.csv",
        "drag_force.png",
        "free_surface.png",
        "pdr.png",
        "pdr.csv",
    ] {
        assert!(r.files.iter().any(|x| x == file), "{file}");
    }
    let pdr =
        std::fs::read_to_string(common::out_dir("bucket_2d", "tiny").join("pdr.csv")).unwrap();
    let ratios: Vec<f64> = pdr
        .lines()
        .skip(1)
        .filter_map(|l| l.split(',').nth(4)?.parse().ok())
        .collect();
    assert!(!ratios.is_empty() && ratios.iter().all(|&q| q >= 0.0 && q.is_finite()));
}

/// Values wrong on their own exit 2 naming the flag; a drag that does not fit the bin exits 1.
#[test]
fn bad_flags_exit_2_and_a_drag_past_the_bin_exits_1() {
    for (flag, value) in [
        ("--rig-angle-deg", "30"),
        ("--drag-damping", "1.5"),
        ("--effective-weight-n", "-1"),
    ] {
        let e = match try_parse_from::<Bucket2dCli, _, _>(["bucket_2d", flag, value]) {
            Err(e) => {
                assert_eq!(clap_exit_code(&e), 2, "{flag} {value}");
                e.to_string()
            }
            Ok(cli) => {
                let e = run(NAME, &cli.common, |exp| run_bucket_2d(exp, &cli)).unwrap_err();
                assert_eq!(e.exit_code(), 2, "{flag} {value}: {e}");
                e.to_string()
            }
        };
        assert!(e.contains(flag) && e.contains(value), "{e}");
    }
    let e = go("past", &["--drag-mm", "200"]).unwrap_err();
    assert_eq!(e.exit_code(), 1, "{e}");
    assert!(e.to_string().contains("bed length"), "{e}");
}

/// The tiny bin on a rig tilted 10 deg, a 30 mm drag (0.3 s) with `--checkpoint-every 0.1`, then `--resume` from its
/// middle checkpoint (the scene is rebuilt with the tilt and the bucket, not refilled): the metrics, `drag.csv`
/// and `pdr.csv` are the same bits as the run that wrote it, and the resumed `vtk/bucket.pvd` lists the same
/// frames, each of which is on disk.
#[test]
fn resumed_drag_gives_the_same_bits() {
    let tilt = ["--rig-angle-deg", "10", "--drag-mm", "30"];
    let with = |name: &str, more: &[&str]| {
        let mut a = tilt.to_vec();
        a.extend_from_slice(more);
        go(name, &a).expect("the run succeeds")
    };
    let full = with("ckpt-full", &["--checkpoint-every", "0.1"]);
    let middle = common::out_dir("bucket_2d", "ckpt-full").join(common::middle_checkpoint(&full));
    // the checkpoint's key holds the scene and material the flags resolved to, not only the flags
    let bytes = std::fs::read(&middle).unwrap();
    assert!(
        common::contains(&bytes, b"BucketSpec {") && common::contains(&bytes, b"BulkMaterial {")
    );
    let resumed = with("ckpt-resumed", &["--resume", middle.to_str().unwrap()]);
    assert_eq!(full.metrics, resumed.metrics);
    assert_eq!(full.steps, resumed.steps);
    let read = |d: &str, f: &str| std::fs::read(common::out_dir("bucket_2d", d).join(f)).unwrap();
    for f in ["drag.csv", "pdr.csv", "vtk/bucket.pvd"] {
        assert_eq!(read("ckpt-full", f), read("ckpt-resumed", f), "{f}");
    }
    common::assert_pvd_frames_on_disk(&common::out_dir("bucket_2d", "ckpt-resumed"), "bucket");
}
