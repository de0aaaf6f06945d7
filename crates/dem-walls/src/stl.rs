//! STL files: read (binary and ASCII, through `stl_io`) with our own validation on top, and
//! write (binary) for a round trip.
//!
//! Validation before parsing: a binary file must be `84 + 50 n` bytes long for the `n` in its
//! header ([`WallError::StlTruncated`] when the last record is cut, [`WallError::StlCountMismatch`]
//! when whole records disagree with the header, [`WallError::StlTooShort`] under 84 bytes); text
//! that does not start with `solid` is [`WallError::StlNotStl`]. After parsing: a NaN or infinite
//! coordinate is [`WallError::StlNonFinite`], a zero-area triangle
//! [`WallError::DegenerateElement`] (or dropped and counted, on request).

use crate::{MeshGeometry, WallError};
use dem_core::check_positive;
use glam::DVec3;
use std::io::Cursor;
use std::path::Path;

/// How to read an STL file.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct StlOptions {
    /// Metres per file unit. Default 1 (the file is in metres); 0.001 for a file in mm.
    pub scale: f64,
    /// Drop zero-area triangles (and count them in [`crate::MeshStats::degenerate_removed`])
    /// instead of refusing the file. Default false: a degenerate face usually means a broken
    /// export, which the user should see.
    pub drop_degenerate: bool,
}

impl Default for StlOptions {
    fn default() -> Self {
        Self {
            scale: 1.0,
            drop_degenerate: false,
        }
    }
}

fn looks_like_text(b: &[u8]) -> bool {
    b.iter()
        .take(84)
        .all(|&c| c.is_ascii_graphic() || c.is_ascii_whitespace())
}

/// Reads an STL file held in memory (see the module docs for the checks).
pub fn read_stl_bytes(bytes: &[u8], opts: &StlOptions) -> Result<MeshGeometry, WallError> {
    check_positive("STL scale", opts.scale)?;
    let binary_len = |b: &[u8]| {
        (b.len() >= 84).then(|| {
            let n = u32::from_le_bytes([b[80], b[81], b[82], b[83]]);
            (n, 84 + 50 * n as usize)
        })
    };
    let text_start = {
        let s = bytes
            .iter()
            .position(|c| !c.is_ascii_whitespace())
            .unwrap_or(0);
        bytes[s..].starts_with(b"solid")
    };
    let exact_binary = matches!(binary_len(bytes), Some((_, e)) if e == bytes.len());
    let mut owned;
    let data: &[u8] = if exact_binary {
        if bytes.starts_with(b"solid") {
            // a binary header may begin with "solid"; stl_io would take it for ASCII
            owned = bytes.to_vec();
            owned[0] = b' ';
            &owned
        } else {
            bytes
        }
    } else if text_start {
        bytes
    } else if bytes.len() < 84 && !looks_like_text(bytes) || bytes.is_empty() {
        return Err(WallError::StlTooShort { len: bytes.len() });
    } else if looks_like_text(bytes) {
        let start: String = String::from_utf8_lossy(&bytes[..bytes.len().min(24)]).into();
        return Err(WallError::StlNotStl { start });
    } else {
        return Err(match binary_len(bytes) {
            None => WallError::StlTooShort { len: bytes.len() },
            Some((count, expected)) => {
                if (bytes.len() - 84) % 50 == 0 {
                    WallError::StlCountMismatch {
                        header: count,
                        data: (bytes.len() - 84) / 50,
                    }
                } else {
                    WallError::StlTruncated {
                        len: bytes.len(),
                        count,
                        expected,
                    }
                }
            }
        });
    };
    let mut cursor = Cursor::new(data);
    let reader = stl_io::create_stl_reader(&mut cursor).map_err(|e| WallError::StlSyntax {
        message: e.to_string(),
    })?;
    let mut vertices = Vec::new();
    let mut tris = Vec::new();
    let mut dropped = 0;
    for (t, tri) in reader.enumerate() {
        let tri = tri.map_err(|e| WallError::StlSyntax {
            message: format!("triangle {t}: {e}"),
        })?;
        let p = tri
            .vertices
            .map(|v| DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64) * opts.scale);
        for (k, v) in p.iter().enumerate() {
            if !v.is_finite() {
                return Err(WallError::StlNonFinite {
                    triangle: t,
                    corner: k,
                    value: tri.vertices[k].0.iter().map(|&c| c as f64).collect(),
                });
            }
        }
        let cr = (p[1] - p[0]).cross(p[2] - p[0]);
        let scale = (p[1] - p[0])
            .length_squared()
            .max((p[2] - p[0]).length_squared());
        if cr.length() <= 1e-12 * scale || scale == 0.0 {
            if opts.drop_degenerate {
                dropped += 1;
                continue;
            }
            return Err(WallError::DegenerateElement {
                element: t,
                measure: 0.5 * cr.length(),
            });
        }
        let base = vertices.len() as u32;
        vertices.extend_from_slice(&p);
        tris.push([base, base + 1, base + 2]);
    }
    let mut g = MeshGeometry::triangles(vertices, tris)?;
    g.set_degenerate_removed(dropped);
    Ok(g)
}

/// Reads an STL file (binary or ASCII) from `path`.
pub fn read_stl(path: &Path, opts: &StlOptions) -> Result<MeshGeometry, WallError> {
    let bytes = std::fs::read(path).map_err(|e| WallError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })?;
    read_stl_bytes(&bytes, opts)
}

/// Writes a triangle mesh as binary STL, coordinates divided by `scale` (metres per file unit;
/// 1 writes metres). Coordinates are stored as f32, as the format requires.
pub fn write_stl_bytes(mesh: &MeshGeometry, scale: f64) -> Result<Vec<u8>, WallError> {
    check_positive("STL scale", scale)?;
    if mesh.dim() != 3 {
        return Err(WallError::DimensionMismatch {
            mesh: mesh.dim(),
            world: 3,
        });
    }
    let v = mesh.vertices();
    let f32v = |p: DVec3| {
        let p = p / scale;
        stl_io::Vector::new([p.x as f32, p.y as f32, p.z as f32])
    };
    let tris: Vec<stl_io::Triangle> = mesh
        .elements()
        .iter()
        .zip(mesh.normals())
        .map(|(c, n)| stl_io::Triangle {
            normal: stl_io::Vector::new([n.x as f32, n.y as f32, n.z as f32]),
            vertices: [0, 1, 2].map(|k| f32v(v[c[k] as usize])),
        })
        .collect();
    let mut out = Vec::with_capacity(84 + 50 * tris.len());
    stl_io::write_stl(&mut out, tris.iter()).map_err(|e| WallError::Io {
        path: "<memory>".into(),
        message: e.to_string(),
    })?;
    Ok(out)
}

/// Writes a triangle mesh to `path` as binary STL (see [`write_stl_bytes`]).
pub fn write_stl(mesh: &MeshGeometry, path: &Path, scale: f64) -> Result<(), WallError> {
    let bytes = write_stl_bytes(mesh, scale)?;
    std::fs::write(path, bytes).map_err(|e| WallError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn cube() -> MeshGeometry {
        crate::bucket::box_mesh(DVec3::ZERO, DVec3::new(0.5, 1.0, 2.0)).unwrap()
    }

    #[test]
    fn round_trip_binary_and_ascii() {
        let m = cube();
        let b = write_stl_bytes(&m, 1e-3).unwrap();
        let r = read_stl_bytes(
            &b,
            &StlOptions {
                scale: 1e-3,
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(r.stats().elements, 12);
        assert_eq!(r.stats().vertices, 8);
        assert_eq!(r.stats().open_edges, 0);
        // f32 storage of mm values: exact for these halves and integers (vertex order may
        // differ: compare sorted)
        let sorted = |g: &MeshGeometry| {
            let mut v: Vec<[f64; 3]> = g.vertices().iter().map(|p| p.to_array()).collect();
            v.sort_by(|a, b| a.partial_cmp(b).unwrap());
            v
        };
        assert_eq!(sorted(&m), sorted(&r));
        assert_eq!(r.stats().front_regions, 1);
        let ascii = b"solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
        let r = read_stl_bytes(ascii, &StlOptions::default()).unwrap();
        assert_eq!(r.stats().elements, 1);
        assert_eq!(r.stats().open_edges, 3);
    }

    #[test]
    fn each_malformed_file_gives_its_error() {
        let good = write_stl_bytes(&cube(), 1.0).unwrap();
        let o = StlOptions::default();
        assert!(matches!(
            read_stl_bytes(&good[..40], &o),
            Err(WallError::StlTooShort { len: 40 })
        ));
        assert!(matches!(
            read_stl_bytes(&good[..good.len() - 7], &o),
            Err(WallError::StlTruncated { count: 12, .. })
        ));
        assert!(matches!(
            read_stl_bytes(&good[..good.len() - 50], &o),
            Err(WallError::StlCountMismatch {
                header: 12,
                data: 11
            })
        ));
        let mut nan = good.clone();
        nan[84 + 12..84 + 16].copy_from_slice(&f32::NAN.to_le_bytes());
        assert!(matches!(
            read_stl_bytes(&nan, &o),
            Err(WallError::StlNonFinite {
                triangle: 0,
                corner: 0,
                ..
            })
        ));
        let mut flat = good.clone();
        // triangle 3: all three corners equal to the first
        let rec = 84 + 3 * 50 + 12;
        let first: Vec<u8> = flat[rec..rec + 12].to_vec();
        flat[rec + 12..rec + 24].copy_from_slice(&first);
        flat[rec + 24..rec + 36].copy_from_slice(&first);
        assert!(matches!(
            read_stl_bytes(&flat, &o),
            Err(WallError::DegenerateElement { element: 3, .. })
        ));
        let dropped = read_stl_bytes(
            &flat,
            &StlOptions {
                drop_degenerate: true,
                ..o
            },
        )
        .unwrap();
        assert_eq!(dropped.stats().degenerate_removed, 1);
        assert_eq!(dropped.stats().elements, 11);
        assert!(dropped.stats().open_edges > 0);
        assert!(matches!(
            read_stl_bytes(b"hello, this is not a mesh", &o),
            Err(WallError::StlNotStl { .. })
        ));
        assert!(matches!(
            read_stl_bytes(
                b"solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 zero 0\n",
                &o
            ),
            Err(WallError::StlSyntax { .. })
        ));
        assert!(matches!(
            read_stl_bytes(b"", &o),
            Err(WallError::StlTooShort { len: 0 })
        ));
        assert!(read_stl_bytes(&good, &StlOptions { scale: -1.0, ..o }).is_err());
        assert!(matches!(
            read_stl(Path::new("/nonexistent/x.stl"), &o),
            Err(WallError::Io { .. })
        ));
    }

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(256))]
        /// Random bytes and random mutations of a valid file never panic the reader.
        #[test]
        fn reader_never_panics(
            raw in proptest::collection::vec(any::<u8>(), 0..400),
            edits in proptest::collection::vec((0usize..700, any::<u8>()), 0..8),
            cut in 0usize..700,
            ascii in any::<bool>(),
        ) {
            let _ = read_stl_bytes(&raw, &StlOptions::default());
            let mut good = if ascii {
                b"solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n".to_vec()
            } else {
                write_stl_bytes(&cube(), 1.0).unwrap()
            };
            for (i, b) in edits {
                let n = good.len();
                good[i % n] = b;
            }
            let n = good.len();
            good.truncate(cut.min(n));
            let _ = read_stl_bytes(&good, &StlOptions::default());
        }
    }
}
