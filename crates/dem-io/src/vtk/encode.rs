//! The one place a data set becomes a VTK XML file.

use crate::atomic::write_atomic;
use crate::IoError;
use glam::DVec3;
use std::path::Path;
use vtkio::model::{ByteOrder, DataSet, Version, Vtk};

/// `[x0, y0, z0, x1, ...]` from 3-vectors.
pub(crate) fn flat3(it: impl ExactSizeIterator<Item = DVec3>) -> Vec<f64> {
    let mut out = Vec::with_capacity(3 * it.len());
    for v in it {
        out.extend_from_slice(&[v.x, v.y, v.z]);
    }
    out
}

/// Encodes `data` as VTK XML (format version 1.0, little endian, UInt64 headers, binary arrays
/// base64-encoded inline: exact f64 values, about 4/3 of the raw size) and writes it atomically.
pub(crate) fn write_xml(path: &Path, title: &str, data: DataSet) -> Result<(), IoError> {
    let vtk = Vtk {
        version: Version::new((1, 0)),
        title: title.into(),
        byte_order: ByteOrder::LittleEndian,
        data,
        file_path: None,
    };
    let mut bytes = Vec::new();
    vtk.write_xml(&mut bytes).map_err(|e| IoError::Vtk {
        path: path.into(),
        reason: e.to_string(),
    })?;
    write_atomic(path, &bytes)
}
