//! The peer benchmark scene (`shared/peer-bench/README.md`): a settled bed of 4 mm spheres in a
//! box of flat walls, with the LIGGGHTS `hooke/stiffness` / LAMMPS `gran/hooke/history` contact
//! law given directly as contact stiffness. Used by the `bench_settled_bed` program and the
//! criterion bench, so both time the same scene.

use crate::{SimulationError, World, WorldConfig};
use dem_contact::{DashpotSpec, LinearParams, LinearSpringDashpot};
use dem_core::{DVec3, Material, MaterialTable, D3};
use dem_walls::{Wall, WallShape};
use std::path::Path;

/// Contact stiffness of the benchmark, N/m (normal).
pub const BENCH_KN: f64 = 1.0e4;
/// Contact stiffness of the benchmark, N/m (tangential, 2/7 kn).
pub const BENCH_KT: f64 = 2857.142857;
/// Normal damping rate, 1/s (restitution 0.5 between particles).
pub const BENCH_GAMMA_N: f64 = 6657.938;
/// Tangential damping rate, 1/s.
pub const BENCH_GAMMA_T: f64 = 3328.969;
/// Friction coefficient.
pub const BENCH_MU: f64 = 0.5;
/// Time step, s.
pub const BENCH_DT: f64 = 1.0e-5;
/// Neighbour skin, m.
pub const BENCH_SKIN: f64 = 0.0008;
/// Sphere density, kg/m^3.
pub const BENCH_DENSITY: f64 = 2500.0;

/// Errors reading a bed file.
#[derive(Debug, thiserror::Error)]
pub enum BedError {
    /// The file could not be read.
    #[error("cannot read bed file {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// A line is not four numbers `x y z r`.
    #[error("{path}:{line}: expected four numbers `x y z r`, found {text:?}")]
    Parse {
        /// The file.
        path: String,
        /// 1-based line number.
        line: usize,
        /// The offending text.
        text: String,
    },
}

/// Reads an `.xyzr` file: one particle per line, `x y z r` in metres. Blank lines and lines
/// starting with `#` are skipped.
pub fn read_xyzr(path: &Path) -> Result<Vec<(DVec3, f64)>, BedError> {
    let name = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| BedError::Io {
        path: name.clone(),
        source,
    })?;
    let mut out = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let t = line.trim();
        if t.is_empty() || t.starts_with('#') {
            continue;
        }
        let v: Vec<f64> = t
            .split_whitespace()
            .filter_map(|s| s.parse().ok())
            .collect();
        if v.len() != 4 || t.split_whitespace().count() != 4 {
            return Err(BedError::Parse {
                path: name,
                line: k + 1,
                text: t.to_string(),
            });
        }
        out.push((DVec3::new(v[0], v[1], v[2]), v[3]));
    }
    Ok(out)
}

/// The box of the peer-bench table for a bed of `n` particles: (Lx, Ly) in m.
pub fn bench_box(n: usize) -> Option<(f64, f64)> {
    match n {
        5000 => Some((0.110, 0.044)),
        20000 => Some((0.220, 0.088)),
        80000 => Some((0.440, 0.176)),
        _ => None,
    }
}

/// Builds the benchmark world: the bed at rest, walls x = 0, x = lx, y = 0, y = ly and the floor
/// z = 0, gravity 9.81 m/s^2 along -z, dt 1e-5 s, skin 0.8 mm, spheres stored in space-filling
/// order. The contact law is the same at pairs and walls (`m* = m/2` for a pair, `m` at a wall).
pub fn settled_bed_world(
    bed: &[(DVec3, f64)],
    lx: f64,
    ly: f64,
) -> Result<World<D3, LinearSpringDashpot>, SimulationError> {
    let mut mats = MaterialTable::new();
    let m = mats.add(Material::new("bench", BENCH_DENSITY)?)?;
    let cfg = WorldConfig::<D3> {
        skin: Some(BENCH_SKIN),
        spatial_sort: true,
        ..WorldConfig::default()
    };
    let mut w = World::new(LinearSpringDashpot::new(), mats, cfg)?;
    let params = LinearParams::direct(
        BENCH_KN,
        BENCH_KT,
        BENCH_MU,
        DashpotSpec::MassProportional {
            gamma_n: BENCH_GAMMA_N,
            gamma_t: BENCH_GAMMA_T,
        },
    )?;
    w.set_pair_params(m, m, params);
    w.set_wall_params(m, m, params);
    let planes = [
        (DVec3::ZERO, DVec3::X),
        (DVec3::new(lx, 0.0, 0.0), -DVec3::X),
        (DVec3::ZERO, DVec3::Y),
        (DVec3::new(0.0, ly, 0.0), -DVec3::Y),
        (DVec3::ZERO, DVec3::Z),
    ];
    for (p, n) in planes {
        w.add_wall(Wall::new(WallShape::plane(p, n)?, m))?;
    }
    for &(x, r) in bed {
        w.add_ball(x, DVec3::ZERO, r, m)?;
    }
    w.set_dt(BENCH_DT)?;
    Ok(w)
}
