//! Walls as VTK poly data: polygons (plane quads, mesh triangles) and line segments, tagged per
//! cell with the wall they belong to and the force on that wall.

use super::encode::{self, flat3};
use crate::IoError;
use dem_core::{check_positive, check_vector, Dim};
use dem_walls::{Wall, WallShape};
use glam::DVec3;
use std::path::Path;
use vtkio::model::{
    Attribute, Attributes, DataArray, DataSet, ElementType, IOBuffer, PolyDataPiece, VertexNumbers,
};

/// What every cell of a [`PolyMesh`] carries as cell data: `wall` (Int32) and `wall_force_n`
/// (Float64 x 3).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct CellTag {
    /// Index of the wall the cell belongs to (-1 for none).
    pub wall: i32,
    /// Force of the particles on that wall in the last step, N (2D: z = 0). Every cell of a wall
    /// carries the whole wall's force (a per-triangle load can be passed by tagging each
    /// triangle on its own).
    pub force_n: DVec3,
}

impl CellTag {
    /// The tag of wall `index` with load `force_n` (N).
    pub fn wall(index: usize, force_n: DVec3) -> Self {
        Self {
            wall: i32::try_from(index).unwrap_or(i32::MAX),
            force_n,
        }
    }
}

/// The cell-data arrays of a wall file.
pub const WALL_FIELDS: [&str; 2] = ["wall", "wall_force_n"];

#[derive(Clone, Debug, Default)]
struct CellList {
    connectivity: Vec<u64>,
    offsets: Vec<u64>,
    tags: Vec<CellTag>,
}

impl CellList {
    fn push(&mut self, vertices: impl IntoIterator<Item = u64>, tag: CellTag) {
        self.connectivity.extend(vertices);
        self.offsets.push(self.connectivity.len() as u64);
        self.tags.push(tag);
    }
}

/// A surface of polygons and a set of line segments in 3D, m: the geometry of the walls of a
/// frame. Built from [`Wall`]s ([`PolyMesh::add_walls`]) or from any vertices and triangles or
/// segments ([`PolyMesh::add_triangles`], [`PolyMesh::add_segments`]), so mesh walls need only
/// pass their vertices and triangles.
#[derive(Clone, Debug, Default)]
pub struct PolyMesh {
    points: Vec<DVec3>,
    lines: CellList,
    polys: CellList,
}

fn check_indices<const K: usize>(
    what: &'static str,
    cells: &[[u32; K]],
    count: usize,
) -> Result<(), IoError> {
    for (index, c) in cells.iter().enumerate() {
        if let Some(&vertex) = c.iter().find(|&&v| v as usize >= count) {
            return Err(IoError::VertexOutOfRange {
                what,
                index,
                vertex,
                count,
            });
        }
    }
    Ok(())
}

fn check_points(vertices: &[DVec3]) -> Result<(), IoError> {
    for &v in vertices {
        check_vector("vertex", v)?;
    }
    Ok(())
}

impl PolyMesh {
    /// An empty mesh.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of points.
    pub fn point_count(&self) -> usize {
        self.points.len()
    }

    /// Number of polygons (quads and triangles).
    pub fn polygon_count(&self) -> usize {
        self.polys.tags.len()
    }

    /// Number of line segments.
    pub fn line_count(&self) -> usize {
        self.lines.tags.len()
    }

    fn append_points(&mut self, vertices: &[DVec3]) -> u64 {
        let base = self.points.len() as u64;
        self.points.extend_from_slice(vertices);
        base
    }

    /// Adds triangles over `vertices` (m); each triangle lists three indices into `vertices`,
    /// counter-clockwise seen from the side its normal points to. Rejects an index out of range
    /// or a non-finite vertex, naming it, and then adds nothing.
    pub fn add_triangles(
        &mut self,
        tag: CellTag,
        vertices: &[DVec3],
        triangles: &[[u32; 3]],
    ) -> Result<(), IoError> {
        check_points(vertices)?;
        check_indices("triangle", triangles, vertices.len())?;
        let base = self.append_points(vertices);
        for t in triangles {
            self.polys.push(t.iter().map(|&v| base + v as u64), tag);
        }
        Ok(())
    }

    /// Adds line segments over `vertices` (m); each segment lists two indices into `vertices`.
    /// Rejects an index out of range or a non-finite vertex, naming it, and then adds nothing.
    pub fn add_segments(
        &mut self,
        tag: CellTag,
        vertices: &[DVec3],
        segments: &[[u32; 2]],
    ) -> Result<(), IoError> {
        check_points(vertices)?;
        check_indices("segment", segments, vertices.len())?;
        let base = self.append_points(vertices);
        for s in segments {
            self.lines.push(s.iter().map(|&v| base + v as u64), tag);
        }
        Ok(())
    }

    /// Adds one planar polygon with the given corners (m, at least 3, in order around it).
    pub fn add_polygon(&mut self, tag: CellTag, corners: &[DVec3]) -> Result<(), IoError> {
        if corners.len() < 3 {
            return Err(IoError::DegeneratePolygon {
                corners: corners.len(),
            });
        }
        check_points(corners)?;
        let base = self.append_points(corners);
        self.polys.push(base..base + corners.len() as u64, tag);
        Ok(())
    }

    /// Adds wall `index`: a 3D plane becomes a square of side `plane_size` (m) centred on its
    /// point, corners counter-clockwise about its normal; a 2D plane (a line) a segment of that
    /// length centred on its point, from `p - h t` to `p + h t` with `t` the normal turned +90
    /// degrees; a segment wall its segment (2D: z = 0). Tagged with `index`
    /// and the wall's recorded force.
    pub fn add_wall<D: Dim>(
        &mut self,
        index: usize,
        wall: &Wall<D>,
        plane_size: f64,
    ) -> Result<(), IoError> {
        let h = 0.5 * check_positive("plane_size", plane_size)?;
        let tag = CellTag::wall(index, D::to_3d(wall.force));
        match wall.shape {
            WallShape::Plane { point, normal } => {
                let (p, n) = (D::to_3d(point), D::to_3d(normal).normalize());
                if D::N == 2 {
                    let t = DVec3::new(-n.y, n.x, 0.0) * h;
                    self.add_segments(tag, &[p - t, p + t], &[[0, 1]])
                } else {
                    let t1 = n.any_orthonormal_vector();
                    // t1 x t2 = n: the corners run counter-clockwise seen from the particle side
                    let t2 = n.cross(t1);
                    let (a, b) = (t1 * h, t2 * h);
                    self.add_polygon(tag, &[p - a - b, p + a - b, p + a + b, p - a + b])
                }
            }
            WallShape::Segment { a, b } => {
                self.add_segments(tag, &[D::to_3d(a), D::to_3d(b)], &[[0, 1]])
            }
        }
    }

    /// Adds every wall of `walls`, tagged by its index (see [`PolyMesh::add_wall`]).
    pub fn add_walls<D: Dim>(&mut self, walls: &[Wall<D>], plane_size: f64) -> Result<(), IoError> {
        for (i, w) in walls.iter().enumerate() {
            self.add_wall(i, w, plane_size)?;
        }
        Ok(())
    }

    /// The mesh as a VTK poly data set: `Lines` and `Polys`, cell data as in [`WALL_FIELDS`]
    /// (lines first, then polygons, the order VTK numbers poly-data cells in).
    pub fn data_set(&self) -> DataSet {
        let tags = || self.lines.tags.iter().chain(&self.polys.tags);
        let cell = vec![
            Attribute::DataArray(DataArray {
                name: WALL_FIELDS[0].into(),
                elem: ElementType::Scalars {
                    num_comp: 1,
                    lookup_table: None,
                },
                data: IOBuffer::I32(tags().map(|t| t.wall).collect()),
            }),
            Attribute::DataArray(DataArray {
                name: WALL_FIELDS[1].into(),
                elem: ElementType::Vectors,
                data: IOBuffer::F64(flat3(
                    tags().map(|t| t.force_n).collect::<Vec<_>>().into_iter(),
                )),
            }),
        ];
        let list = |c: &CellList| {
            (!c.tags.is_empty()).then(|| VertexNumbers::XML {
                connectivity: c.connectivity.clone(),
                offsets: c.offsets.clone(),
            })
        };
        DataSet::inline(PolyDataPiece {
            points: IOBuffer::F64(flat3(self.points.iter().copied())),
            verts: None,
            lines: list(&self.lines),
            polys: list(&self.polys),
            strips: None,
            data: Attributes {
                point: Vec::new(),
                cell,
            },
        })
    }

    /// Writes the mesh to `path` (a `.vtp` VTK XML poly data file, binary base64 inline),
    /// atomically.
    pub fn write(&self, path: &Path) -> Result<(), IoError> {
        encode::write_xml(path, "walls", self.data_set())
    }
}
