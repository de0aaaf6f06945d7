//! The scenes of the speed benchmarks beyond the peer beds (issue 7, items 3 and 4): a loose
//! jittered-lattice fill of equal spheres for a bed of any size ([`lattice_bed`], settled by the
//! `bench_make_bed` program), the `.xyzr` bed files with their box ([`write_xyzr`],
//! [`box_header`]), the gravel shapes scaled to the benchmark's sphere size ([`gravel_shapes`])
//! and the peak resident memory of the process ([`peak_rss_bytes`]).

use crate::error::{ExperimentError, Result};
use dem::dem_clump::builtin;
use dem::dem_clump::generate::{ShapeDistribution, SizeDistribution};
use dem::dem_clump::ClumpTemplate;
use dem_core::{DVec3, D3};
use std::io::Write as _;
use std::path::Path;

/// Floor area per sphere of the peer beds, m^2: `0.440 m x 0.176 m / 80 000` (the beds of
/// `shared/peer-bench/`, about 17 diameters deep).
pub const PEER_AREA_PER_SPHERE: f64 = 0.440 * 0.176 / 80_000.0;

/// Length / width of the peer beds' boxes (0.440 / 0.176).
pub const PEER_ASPECT: f64 = 2.5;

/// The box `(Lx, Ly)` (m) of a bed of `n` spheres as deep as the peer beds: the floor area
/// `n x` [`PEER_AREA_PER_SPHERE`] at the aspect [`PEER_ASPECT`].
pub fn peer_like_box(n: usize) -> (f64, f64) {
    let area = n as f64 * PEER_AREA_PER_SPHERE;
    let ly = (area / PEER_ASPECT).sqrt();
    (PEER_ASPECT * ly, ly)
}

/// SplitMix64: a small seeded generator, so the fill needs no dependency and gives the same
/// bits everywhere.
struct SplitMix(u64);

impl SplitMix {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// Horizontal spacing of [`lattice_bed`]'s lattice, in diameters.
pub const LATTICE_SPACING: f64 = 1.15;
/// Vertical spacing of [`lattice_bed`]'s layers, in diameters.
pub const LATTICE_LAYER: f64 = 1.05;
/// Largest horizontal jitter of a sphere about its lattice site, in diameters (each axis).
pub const LATTICE_JITTER: f64 = 0.05;

/// `n` spheres of radius `radius` (m) placed loose in the box `0 <= x <= lx`, `0 <= y <= ly`,
/// `z >= 0`: layers [`LATTICE_LAYER`] diameters apart, the lowest touching nothing (its centres
/// at `1.05 radius`), each a square lattice of spacing [`LATTICE_SPACING`] diameters shifted by
/// its own random offset (so the layers' sites do not stack in columns), each sphere moved by up
/// to [`LATTICE_JITTER`] diameters along x and y. No two spheres overlap and none touches a wall
/// (the spacing less twice the jitter is 1.05 diameters; layers are 1.05 diameters apart). The
/// top layer is filled in lattice order and may be partial. Seeded: the same `seed` gives the
/// same bits. Solid fraction `pi / 6 / (1.15^2 x 1.05)` = 0.377 before settling.
///
/// A box too small for one sphere per layer, or a radius or size that is not positive and
/// finite, is an error naming the value.
pub fn lattice_bed(
    n: usize,
    lx: f64,
    ly: f64,
    radius: f64,
    seed: u64,
) -> Result<Vec<(DVec3, f64)>> {
    for (flag, v) in [("--box (Lx)", lx), ("--box (Ly)", ly), ("radius", radius)] {
        if !(v.is_finite() && v > 0.0) {
            return Err(ExperimentError::bad_flag(
                flag,
                v,
                "must be positive and finite",
            ));
        }
    }
    let d = 2.0 * radius;
    let s = LATTICE_SPACING * d;
    let j = LATTICE_JITTER * d;
    // the sites of a layer lie in [margin, L - margin] whatever the offset (below 1 spacing),
    // margin = radius + jitter + 0.025 d: no sphere touches a side wall
    let margin = radius + j + 0.025 * d;
    let count = |l: f64| ((l - 2.0 * margin - s) / s).floor() + 1.0;
    let (nx, ny) = (count(lx), count(ly));
    if nx < 1.0 || ny < 1.0 {
        return Err(ExperimentError::bad_flag(
            "--box",
            format!("{lx},{ly}"),
            format!(
                "too small for a layer of spheres of radius {radius} m at spacing {s} m \
                 (each side must be at least {} m)",
                2.0 * margin + s
            ),
        ));
    }
    let (nx, ny) = (nx as usize, ny as usize);
    let mut rng = SplitMix(seed ^ 0x5DEE_CE66_D1CE_B00C);
    let mut out = Vec::with_capacity(n);
    let mut layer = 0usize;
    while out.len() < n {
        let z = 1.05 * radius + layer as f64 * LATTICE_LAYER * d;
        let (ox, oy) = (rng.unit() * s, rng.unit() * s);
        'layer: for iy in 0..ny {
            for ix in 0..nx {
                if out.len() == n {
                    break 'layer;
                }
                let jx = (2.0 * rng.unit() - 1.0) * j;
                let jy = (2.0 * rng.unit() - 1.0) * j;
                let x = margin + ox + ix as f64 * s + jx;
                let y = margin + oy + iy as f64 * s + jy;
                out.push((DVec3::new(x, y, z), radius));
            }
        }
        layer += 1;
    }
    Ok(out)
}

/// Writes a bed as an `.xyzr` file (`x y z r` in m, one sphere a line, each number in the shortest
/// form that reads back to the same bits), the first line `# box LX LY` (m), which [`box_header`] reads
/// and `dem::bench_scene::read_xyzr` skips as a comment. Atomic (temporary file, then rename).
pub fn write_xyzr(path: &Path, bed: &[(DVec3, f64)], lx: f64, ly: f64) -> Result<()> {
    crate::output::write_atomic(path, |w| {
        writeln!(w, "# box {lx:e} {ly:e}")?;
        for (x, r) in bed {
            writeln!(w, "{:e} {:e} {:e} {:e}", x.x, x.y, x.z, r)?;
        }
        Ok(())
    })
}

/// The box `(Lx, Ly)` (m) of a bed file's first line `# box LX LY`, if it has one (the peer
/// beds have none). Reads only the first line.
pub fn box_header(path: &Path) -> Result<Option<(f64, f64)>> {
    use std::io::BufRead;
    let f = std::fs::File::open(path).map_err(|e| ExperimentError::io(path, e))?;
    let mut line = String::new();
    std::io::BufReader::new(f)
        .read_line(&mut line)
        .map_err(|e| ExperimentError::io(path, e))?;
    let Some(rest) = line.trim().strip_prefix("# box") else {
        return Ok(None);
    };
    let v: Vec<&str> = rest.split_whitespace().collect();
    let parse = |s: &str| s.parse::<f64>().ok().filter(|x| x.is_finite() && *x > 0.0);
    match (
        v.len(),
        v.first().and_then(|s| parse(s)),
        v.get(1).and_then(|s| parse(s)),
    ) {
        (2, Some(a), Some(b)) => Ok(Some((a, b))),
        _ => Err(ExperimentError::bad_flag(
            "--bed",
            path.display(),
            format!(
                "first line {:?}: expected `# box LX LY` with two positive lengths in m",
                line.trim()
            ),
        )),
    }
}

/// The gravel shape distribution of the paper ([`builtin::gravel_distribution`]: the four shapes
/// in their count fractions, each with the sieve distribution 9.5-37.5 mm) with every sieve size
/// multiplied by `scale`; with `spheres_only`, the sphere shape alone with the same sizes (the
/// plain-sphere bed of the clump benchmark's comparison).
pub fn gravel_shapes(scale: f64, spheres_only: bool) -> Result<ShapeDistribution<D3>> {
    if !(scale.is_finite() && scale > 0.0) {
        return Err(ExperimentError::bad_flag(
            "--scale",
            scale,
            "must be positive and finite",
        ));
    }
    let err = |e: dem::dem_clump::ClumpError| ExperimentError::impossible(e.to_string());
    let sieves: Vec<f64> = builtin::GRAVEL_SIEVES.iter().map(|s| s * scale).collect();
    let size = SizeDistribution::sieve(sieves, builtin::GRAVEL_PASSING.to_vec()).map_err(err)?;
    let shapes: Vec<(ClumpTemplate<D3>, f64, SizeDistribution)> = if spheres_only {
        vec![(builtin::gravel_sphere(), 1.0, size)]
    } else {
        [
            builtin::gravel_elongated(),
            builtin::gravel_pyramid(),
            builtin::gravel_flat(),
            builtin::gravel_sphere(),
        ]
        .into_iter()
        .zip(builtin::GRAVEL_FRACTIONS)
        .map(|(t, f)| (t, f, size.clone()))
        .collect()
    };
    ShapeDistribution::new(shapes).map_err(err)
}

/// Mean member spheres per clump of a shape distribution (by the count fractions).
pub fn mean_members(shapes: &ShapeDistribution<D3>) -> f64 {
    let total: f64 = shapes.entries.iter().map(|e| e.fraction).sum();
    shapes
        .entries
        .iter()
        .map(|e| e.fraction * e.template.len() as f64)
        .sum::<f64>()
        / total
}

/// The peak resident set size of this process so far, bytes (`VmHWM` of `/proc/self/status`, the
/// number `/usr/bin/time -v` reports as "Maximum resident set size"); `None` where there is no
/// such file (not Linux).
pub fn peak_rss_bytes() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// CPU time this process has used so far, user + system, all threads, s (`utime + stime` of
/// `/proc/self/stat`, in the kernel's fixed 100 ticks per second of that file, so 10 ms
/// resolution); `None` where there is no such file. On a loaded machine the CPU time of a timed
/// section says what it cost, where its wall time also counts the waits for a core.
pub fn process_cpu_seconds() -> Option<f64> {
    stat_cpu_seconds(&std::fs::read_to_string("/proc/self/stat").ok()?)
}

/// `utime + stime` (s) of a `/proc/PID/stat` line.
fn stat_cpu_seconds(s: &str) -> Option<f64> {
    // the command name (field 2) is in parentheses and may hold spaces: count after the last ')'
    let rest = &s[s.rfind(')')? + 1..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    // fields 14 and 15 of the line are the 12th and 13th after the name
    let utime: f64 = f.get(11)?.parse().ok()?;
    let stime: f64 = f.get(12)?.parse().ok()?;
    Some((utime + stime) / 100.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The fill's promises, checked on 3000 spheres by brute force: the count, no overlap, inside
    /// the box clear of the walls, the same bits for the same seed and other bits for another.
    #[test]
    fn lattice_bed_is_loose_inside_and_seeded() {
        let (lx, ly) = (0.05, 0.03);
        let r = 0.002;
        let bed = lattice_bed(3000, lx, ly, r, 7).unwrap();
        assert_eq!(bed.len(), 3000);
        for (i, (a, ra)) in bed.iter().enumerate() {
            assert!(a.x - ra > 0.0 && a.x + ra < lx, "{a}");
            assert!(a.y - ra > 0.0 && a.y + ra < ly, "{a}");
            assert!(a.z - ra > 0.0, "{a}");
            for (b, rb) in &bed[..i] {
                assert!((*a - *b).length() > ra + rb, "{a} overlaps {b}");
            }
        }
        assert_eq!(bed, lattice_bed(3000, lx, ly, r, 7).unwrap());
        assert_ne!(bed, lattice_bed(3000, lx, ly, r, 8).unwrap());
        assert!(lattice_bed(10, 0.005, ly, r, 1).is_err());
        assert!(lattice_bed(10, lx, ly, -r, 1).is_err());
    }

    #[test]
    fn bed_file_round_trips_with_its_box() {
        let dir = crate::output::test_dir::fresh("bench_beds_xyzr");
        let path = dir.join("bed.xyzr");
        let bed = lattice_bed(50, 0.03, 0.03, 0.002, 1).unwrap();
        write_xyzr(&path, &bed, 0.03, 0.0301).unwrap();
        assert_eq!(box_header(&path).unwrap(), Some((0.03, 0.0301)));
        assert_eq!(dem::bench_scene::read_xyzr(&path).unwrap(), bed);
        std::fs::write(&path, "# box 1\n0 0 0 1\n").unwrap();
        assert!(box_header(&path).is_err());
        std::fs::write(&path, "0 0 0 1\n").unwrap();
        assert_eq!(box_header(&path).unwrap(), None);
    }

    /// A `/proc/PID/stat` line with a command name holding spaces and a ')' (as the kernel
    /// writes it): utime 250 and stime 30 ticks are 2.8 s.
    #[test]
    fn cpu_time_is_read_from_the_stat_fields() {
        let line = "4242 (my (odd) prog) R 1 4242 4242 0 -1 4194304 150 0 0 0 250 30 0 0 20 0 3 0 \
                    100 1000000 200 18446744073709551615";
        assert_eq!(stat_cpu_seconds(line), Some(2.8));
        assert_eq!(stat_cpu_seconds("4242 (x) R 1 2"), None);
        assert!(process_cpu_seconds().is_none_or(|c| c >= 0.0));
    }

    #[test]
    fn peer_like_box_matches_the_peer_beds() {
        let (lx, ly) = peer_like_box(80_000);
        assert!((lx - 0.44).abs() < 1e-12 && (ly - 0.176).abs() < 1e-12);
        let (lx, ly) = peer_like_box(20_000);
        assert!((lx - 0.22).abs() < 1e-12 && (ly - 0.088).abs() < 1e-12);
    }

    #[test]
    fn gravel_shapes_keep_the_fractions_and_count_members() {
        let g = gravel_shapes(0.2, false).unwrap();
        // 0.30 x 3 + 0.25 x 4 + 0.25 x 4 + 0.20 x 1 members
        assert!((mean_members(&g) - 3.1).abs() < 1e-12);
        let s = gravel_shapes(0.2, true).unwrap();
        assert_eq!(mean_members(&s), 1.0);
        assert!((s.entries[0].size.max_size() - 0.2 * 37.5e-3).abs() < 1e-15);
        assert!(gravel_shapes(0.0, false).is_err());
    }
}
