//! Particles as a VTK unstructured grid: one vertex cell per centre, the state as point data.

use super::encode::{self, flat3};
use crate::IoError;
use dem_core::{Dim, ParticleSet, NO_BODY};
use std::path::Path;
use vtkio::model::{
    Attribute, Attributes, CellType, Cells, DataArray, DataSet, ElementType, IOBuffer,
    UnstructuredGridPiece, VertexNumbers,
};

/// The point-data arrays of a particle file, in the order written:
///
/// | name | type | components | meaning |
/// | --- | --- | --- | --- |
/// | `radius_m` | Float64 | 1 | radius, m (scale a sphere glyph by it, scale factor 2 for the diameter) |
/// | `id` | UInt64 | 1 | global particle id ([`dem_core::ParticleId`]) |
/// | `body` | Int64 | 1 | clump (rigid body) id, -1 for a free particle ([`NO_BODY`]) |
/// | `material` | Int32 | 1 | material id |
/// | `velocity_m_per_s` | Float64 | 3 | centre velocity, m/s (2D: z = 0) |
/// | `force_n` | Float64 | 3 | resultant force on the particle in the last step, N (2D: z = 0) |
/// | `omega_rad_per_s` | Float64 | 3 | angular velocity, rad/s, counter-clockwise positive (2D: (0, 0, w)) |
pub const PARTICLE_FIELDS: [&str; 7] = [
    "radius_m",
    "id",
    "body",
    "material",
    "velocity_m_per_s",
    "force_n",
    "omega_rad_per_s",
];

fn vectors(name: &str, v: Vec<f64>) -> Attribute {
    Attribute::DataArray(DataArray {
        name: name.into(),
        elem: ElementType::Vectors,
        data: IOBuffer::F64(v),
    })
}

fn scalars(name: &str, data: IOBuffer) -> Attribute {
    Attribute::DataArray(DataArray {
        name: name.into(),
        elem: ElementType::Scalars {
            num_comp: 1,
            lookup_table: None,
        },
        data,
    })
}

/// The particles as a VTK data set: points are the centres in 3D (2D: z = 0), one `Vertex` cell per
/// particle (ParaView draws no point set without cells), point data as listed in
/// [`PARTICLE_FIELDS`].
pub fn particles_data_set<D: Dim>(p: &ParticleSet<D>) -> DataSet {
    let n = p.len();
    let points = flat3(p.position.iter().map(|&x| D::to_3d(x)));
    let velocity = flat3(p.velocity.iter().map(|&x| D::to_3d(x)));
    let force = flat3(p.force.iter().map(|&x| D::to_3d(x)));
    let omega = flat3(p.omega.iter().map(|&w| D::ang_to_3d(w)));
    let body: Vec<i64> = p
        .body
        .iter()
        .map(|&b| if b == NO_BODY { -1 } else { b as i64 })
        .collect();
    let point = vec![
        scalars("radius_m", IOBuffer::F64(p.radius.clone())),
        scalars("id", IOBuffer::U64(p.id.iter().map(|i| i.0).collect())),
        scalars("body", IOBuffer::I64(body)),
        scalars(
            "material",
            IOBuffer::I32(p.material.iter().map(|m| m.0 as i32).collect()),
        ),
        vectors("velocity_m_per_s", velocity),
        vectors("force_n", force),
        vectors("omega_rad_per_s", omega),
    ];
    debug_assert_eq!(point.len(), PARTICLE_FIELDS.len());
    DataSet::inline(UnstructuredGridPiece {
        points: IOBuffer::F64(points),
        cells: Cells {
            cell_verts: VertexNumbers::XML {
                connectivity: (0..n as u64).collect(),
                offsets: (1..=n as u64).collect(),
            },
            types: vec![CellType::Vertex; n],
        },
        data: Attributes {
            point,
            cell: Vec::new(),
        },
    })
}

/// Writes the particles to `path` (a `.vtu` VTK XML unstructured grid, binary base64 inline),
/// atomically. See [`particles_data_set`] for what it holds.
pub fn write_particles<D: Dim>(path: &Path, p: &ParticleSet<D>) -> Result<(), IoError> {
    encode::write_xml(path, "particles", particles_data_set(p))
}
