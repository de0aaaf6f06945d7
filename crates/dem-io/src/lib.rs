//! # dem-io
//!
//! Output for people: what a DEM run looks like, in files ParaView opens.
//!
//! * [`vtk::VtkSeries`] — one VTK XML file of particles (`.vtu`) and one of walls (`.vtp`) per
//!   saved frame, and `.pvd` collections rewritten atomically after every frame, so a series
//!   opens in ParaView even when the run was interrupted.
//! * [`vtk::write_particles`] — centres as points (2D: z = 0), radius, global id, clump id
//!   (`body`, -1 for a free particle), material, velocity, force and spin as point data.
//! * [`vtk::PolyMesh`] — walls as polygons and line segments: plane walls as finite squares,
//!   segments as lines, and any vertices with triangles or segments (mesh walls), each cell
//!   tagged with its wall and that wall's load.
//!
//! Files are encoded by the `vtkio` crate (VTK XML format 1.0, little endian, binary arrays
//! base64-encoded inline, so f64 values survive exactly) and written to a temporary file that is
//! renamed into place. The crate depends only on `dem-core` and `dem-walls`: it takes a
//! `&ParticleSet<D>` and `&[Wall<D>]`, not a world, so the facade, the experiment programs and a
//! downstream project can all use it.
//!
//! ```
//! use dem_core::prelude::*;
//! use dem_io::vtk::VtkSeries;
//! use dem_walls::{Wall, WallShape};
//!
//! fn two_frames<D: Dim>(dir: &std::path::Path) -> usize {
//!     let mat = Material::new("glass", 2500.0).unwrap();
//!     let mut p = ParticleSet::<D>::new();
//!     p.add_ball(D::up() * 0.02, D::Vector::ZERO, 0.01, &mat, MaterialId(0)).unwrap();
//!     let floor = Wall::new(WallShape::plane(D::Vector::ZERO, D::up()).unwrap(), MaterialId(0));
//!     let mut series = VtkSeries::new(dir, "drop").unwrap();
//!     series.write_frame(0.0, &p, &[floor.clone()]).unwrap();
//!     p.position[0] = D::up() * 0.015;
//!     series.write_frame(0.01, &p, &[floor]).unwrap();
//!     series.frames().len()
//! }
//! let dir = std::env::temp_dir().join(format!("dem-io-doc-{}", std::process::id()));
//! assert_eq!(two_frames::<D2>(&dir.join("2d")), 2);
//! assert_eq!(two_frames::<D3>(&dir.join("3d")), 2);
//! assert!(dir.join("3d/drop.pvd").exists() && dir.join("3d/drop_walls_000001.vtp").exists());
//! # std::fs::remove_dir_all(&dir).ok();
//! ```
#![warn(missing_docs)]

mod atomic;
mod error;
pub mod vtk;

pub use atomic::write_atomic;
pub use error::IoError;
pub use vtk::{CellTag, Frame, PolyMesh, VtkSeries};
/// The VTK crate the files are encoded with, for readers of them (tests, converters).
pub use vtkio;
