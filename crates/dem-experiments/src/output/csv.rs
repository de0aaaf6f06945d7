//! CSV tables of numbers: a header line of column names, then one line per row.

use super::temp_path;
use crate::error::{ExperimentError, Result};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// A CSV file written row by row, for time series too long to keep in memory.
///
/// Numbers are written in Rust's shortest round-trip form (`2e-6` as `0.000002`, every digit kept), so a
/// reader gets the same f64 back. Rows go to a temporary file that [`CsvWriter::finish`] renames into place;
/// a writer dropped without `finish` (a failed run) removes it. Column names follow the metric rule, snake_case
/// with the unit as suffix: `time_s,w1_rad_per_s`.
#[derive(Debug)]
pub struct CsvWriter {
    path: PathBuf,
    tmp: PathBuf,
    out: Option<BufWriter<File>>,
    columns: usize,
    rows: usize,
}

impl CsvWriter {
    /// Creates the file (and its directory) and writes the header.
    pub fn create(path: impl AsRef<Path>, header: &[&str]) -> Result<Self> {
        let path = path.as_ref().to_path_buf();
        if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            super::create_dir(parent)?;
        }
        let tmp = temp_path(&path, false);
        let file = File::create(&tmp).map_err(|e| ExperimentError::io(&path, e))?;
        let mut w = Self {
            path,
            tmp,
            out: Some(BufWriter::new(file)),
            columns: header.len(),
            rows: 0,
        };
        let line = header.join(",");
        w.write_line(&line)?;
        Ok(w)
    }

    fn write_line(&mut self, line: &str) -> Result<()> {
        let out = self.out.as_mut().expect("writer is open until finish");
        writeln!(out, "{line}").map_err(|e| ExperimentError::io(&self.path, e))
    }

    /// Appends one row; it must have as many values as the header has columns.
    pub fn row(&mut self, values: &[f64]) -> Result<()> {
        if values.len() != self.columns {
            return Err(ExperimentError::run_failed(format!(
                "{}: row {} has {} values for {} columns",
                self.path.display(),
                self.rows + 1,
                values.len(),
                self.columns
            )));
        }
        let mut line = String::with_capacity(values.len() * 12);
        for (i, v) in values.iter().enumerate() {
            if i > 0 {
                line.push(',');
            }
            line.push_str(&v.to_string());
        }
        self.rows += 1;
        self.write_line(&line)
    }

    /// Rows written so far, header not counted.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Flushes, syncs and renames the file into place; returns its path.
    pub fn finish(mut self) -> Result<PathBuf> {
        let out = self.out.take().expect("finish is called once");
        let result = (|| {
            let file = out.into_inner().map_err(|e| e.into_error())?;
            file.sync_all()?;
            drop(file);
            std::fs::rename(&self.tmp, &self.path)
        })();
        match result {
            Ok(()) => Ok(self.path.clone()),
            Err(e) => Err(ExperimentError::io(&self.path, e)),
        }
    }
}

impl Drop for CsvWriter {
    fn drop(&mut self) {
        if self.out.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// Writes a whole table at once: the header, then each row (all of the header's length).
pub fn write_csv<R: AsRef<[f64]>>(
    path: impl AsRef<Path>,
    header: &[&str],
    rows: impl IntoIterator<Item = R>,
) -> Result<PathBuf> {
    let mut w = CsvWriter::create(path, header)?;
    for r in rows {
        w.row(r.as_ref())?;
    }
    w.finish()
}

/// Writes a table given as columns of equal length (`time`, `mass`, ...), one per header name.
pub fn write_csv_columns(
    path: impl AsRef<Path>,
    header: &[&str],
    columns: &[&[f64]],
) -> Result<PathBuf> {
    let path = path.as_ref();
    if columns.len() != header.len() {
        return Err(ExperimentError::run_failed(format!(
            "{}: {} columns for {} header names",
            path.display(),
            columns.len(),
            header.len()
        )));
    }
    let n = columns.first().map_or(0, |c| c.len());
    if let Some(bad) = columns.iter().position(|c| c.len() != n) {
        return Err(ExperimentError::run_failed(format!(
            "{}: column '{}' has {} values, the first has {n}",
            path.display(),
            header[bad],
            columns[bad].len()
        )));
    }
    let mut w = CsvWriter::create(path, header)?;
    let mut row = vec![0.0; columns.len()];
    for i in 0..n {
        for (slot, c) in row.iter_mut().zip(columns) {
            *slot = c[i];
        }
        w.row(&row)?;
    }
    w.finish()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::test_dir;

    #[test]
    fn writes_header_and_round_trip_numbers() {
        let dir = test_dir::fresh("csv");
        let path = dir.join("omega_body.csv");
        let rows = [[0.0, 1.0, -2.5], [2e-6, 1.0 / 3.0, 1e300]];
        write_csv(&path, &["time_s", "w1_rad_per_s", "w2_rad_per_s"], rows).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "time_s,w1_rad_per_s,w2_rad_per_s");
        assert_eq!(lines.len(), 3);
        let back: Vec<f64> = lines[2].split(',').map(|s| s.parse().unwrap()).collect();
        assert_eq!(back, rows[1]);
    }

    #[test]
    fn wrong_row_length_fails_and_leaves_nothing() {
        let dir = test_dir::fresh("csv-bad");
        let path = dir.join("t.csv");
        let r = write_csv(&path, &["a_s", "b_m"], [vec![1.0]]);
        assert!(r.is_err());
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
    }

    #[test]
    fn columns() {
        let dir = test_dir::fresh("csv-cols");
        let path = dir.join("m.csv");
        write_csv_columns(&path, &["time_s", "mass_kg"], &[&[0.0, 1.0], &[88.1, 86.0]]).unwrap();
        assert_eq!(
            std::fs::read_to_string(&path).unwrap(),
            "time_s,mass_kg\n0,88.1\n1,86\n"
        );
        assert!(write_csv_columns(&path, &["time_s", "mass_kg"], &[&[0.0, 1.0], &[88.1]]).is_err());
    }
}
