//! VTK XML output for ParaView: particle files, wall files, and the `.pvd` series that ties
//! the frames to their times.
//!
//! [`VtkSeries`] writes, per frame `k` (numbered from 0 in the order written):
//! - `DIR/NAME_kkkkkk.vtu`: the particles ([`write_particles`], fields [`PARTICLE_FIELDS`]);
//! - `DIR/NAME_walls_kkkkkk.vtp`: the walls ([`PolyMesh`], fields [`WALL_FIELDS`]), when there
//!   are any;
//!
//! and after each frame rewrites `DIR/NAME.pvd` (particles) and `DIR/NAME_walls.pvd` (walls)
//! atomically, so ParaView opens the series up to the last complete frame even if the run is
//! killed. Particles and walls are two series, not two parts of one, so a Glyph filter on the
//! particles (sphere, scale by `radius_m`, factor 2) does not touch the walls.

mod encode;
mod mesh;
mod particles;

pub use mesh::{CellTag, PolyMesh, WALL_FIELDS};
pub use particles::{particles_data_set, write_particles, PARTICLE_FIELDS};

use crate::atomic::write_atomic;
use crate::IoError;
use dem_core::{check_finite, check_positive, Dim, ParticleSet, VecOps};
use dem_walls::Wall;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One frame of a [`VtkSeries`]: its time and file names (relative to the series directory).
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Simulated time of the frame, s.
    pub time_s: f64,
    /// The particle file, `NAME_kkkkkk.vtu`.
    pub particles: String,
    /// The wall file, `NAME_walls_kkkkkk.vtp`, when the frame has walls or meshes.
    pub walls: Option<String>,
}

/// A time series of VTK frames in one directory, with its `.pvd` collections (see the module
/// docs for the files).
#[derive(Clone, Debug)]
pub struct VtkSeries {
    dir: PathBuf,
    name: String,
    plane_size: Option<f64>,
    frames: Vec<Frame>,
}

impl VtkSeries {
    /// A series named `name` (letters, digits, `_`, `-`, `.`; it starts every file name) in
    /// `dir`, created if missing. No file is written until the first frame.
    pub fn new(dir: impl AsRef<Path>, name: &str) -> Result<Self, IoError> {
        let ok = !name.is_empty()
            && name
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
        if !ok {
            return Err(IoError::BadName { name: name.into() });
        }
        let dir = dir.as_ref().to_path_buf();
        std::fs::create_dir_all(&dir).map_err(|e| IoError::file(&dir, e))?;
        Ok(Self {
            dir,
            name: name.into(),
            plane_size: None,
            frames: Vec::new(),
        })
    }

    /// Sets the side (3D) or length (2D) of the square drawn for each plane wall, m (> 0).
    /// Default: from the first frame, twice the largest extent of the particles' bounding box
    /// plus eight times the largest radius (1 m without particles), then kept for the series so
    /// the planes do not change size between frames.
    pub fn with_plane_size(mut self, size_m: f64) -> Result<Self, IoError> {
        self.plane_size = Some(check_positive("plane_size", size_m)?);
        Ok(self)
    }

    /// The directory of the series.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// `DIR/NAME.pvd`, the particle series to open in ParaView.
    pub fn pvd_path(&self) -> PathBuf {
        self.dir.join(format!("{}.pvd", self.name))
    }

    /// `DIR/NAME_walls.pvd`, the wall series (written once a frame has walls).
    pub fn walls_pvd_path(&self) -> PathBuf {
        self.dir.join(format!("{}_walls.pvd", self.name))
    }

    /// The series continued after `frames` (a resumed run): the next frame is number `frames.len()`, and
    /// the `.pvd` collections list these first. Their files must be in [`VtkSeries::dir`] already.
    pub fn with_frames(mut self, frames: Vec<Frame>) -> Self {
        self.frames = frames;
        self
    }

    /// The frames written so far.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }

    /// Writes frame number `frames().len()` at simulated time `time_s` (s, finite): the
    /// particles and the walls (planes as squares, see [`VtkSeries::with_plane_size`]), then
    /// rewrites the `.pvd` collections. Returns the frame.
    pub fn write_frame<D: Dim>(
        &mut self,
        time_s: f64,
        particles: &ParticleSet<D>,
        walls: &[Wall<D>],
    ) -> Result<&Frame, IoError> {
        self.write_frame_with_mesh(time_s, particles, walls, &PolyMesh::new())
    }

    /// As [`VtkSeries::write_frame`], with `extra` (triangles or segments of mesh walls, built
    /// with [`PolyMesh::add_triangles`]) added to the frame's wall file.
    pub fn write_frame_with_mesh<D: Dim>(
        &mut self,
        time_s: f64,
        particles: &ParticleSet<D>,
        walls: &[Wall<D>],
        extra: &PolyMesh,
    ) -> Result<&Frame, IoError> {
        check_finite("time_s", time_s)?;
        let k = self.frames.len();
        let particle_file = format!("{}_{k:06}.vtu", self.name);
        write_particles(&self.dir.join(&particle_file), particles)?;
        let wall_file = if walls.is_empty() && extra.point_count() == 0 {
            None
        } else {
            let size = *self
                .plane_size
                .get_or_insert_with(|| default_plane_size(particles));
            let mut mesh = extra.clone();
            mesh.add_walls(walls, size)?;
            let f = format!("{}_walls_{k:06}.vtp", self.name);
            mesh.write(&self.dir.join(&f))?;
            Some(f)
        };
        self.frames.push(Frame {
            time_s,
            particles: particle_file,
            walls: wall_file,
        });
        let parts = self
            .frames
            .iter()
            .map(|f| (f.time_s, Some(f.particles.as_str())));
        write_atomic(&self.pvd_path(), pvd(parts).as_bytes())?;
        if self.frames.iter().any(|f| f.walls.is_some()) {
            let parts = self.frames.iter().map(|f| (f.time_s, f.walls.as_deref()));
            write_atomic(&self.walls_pvd_path(), pvd(parts).as_bytes())?;
        }
        Ok(&self.frames[k])
    }
}

fn default_plane_size<D: Dim>(p: &ParticleSet<D>) -> f64 {
    if p.is_empty() {
        return 1.0;
    }
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for &x in &p.position {
        let x = D::to_3d(x);
        for (c, v) in [x.x, x.y, x.z].into_iter().enumerate() {
            lo[c] = lo[c].min(v);
            hi[c] = hi[c].max(v);
        }
    }
    let extent = (0..D::Vector::COMPONENTS)
        .map(|c| hi[c] - lo[c])
        .fold(0.0, f64::max);
    let size = 2.0 * extent + 8.0 * p.max_radius();
    if size.is_finite() && size > 0.0 {
        size
    } else {
        1.0
    }
}

/// A ParaView collection file listing `(time_s, file)` in order (frames without a file left out).
fn pvd<'a>(frames: impl Iterator<Item = (f64, Option<&'a str>)>) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n\
         <VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    for (t, file) in frames {
        if let Some(file) = file {
            // `{}` of an f64 is the shortest text that parses back to the same bits
            let _ = writeln!(
                s,
                "    <DataSet timestep=\"{t}\" group=\"\" part=\"0\" file=\"{file}\"/>"
            );
        }
    }
    s.push_str("  </Collection>\n</VTKFile>\n");
    s
}
