//! Output files: atomic writes ([`write_atomic`]), CSV tables ([`CsvWriter`], [`write_csv`]), PNG line plots
//! ([`LinePlot`]), the progress bar ([`Progress`]) and VTK frames for ParaView ([`vtk`], re-exported from
//! `dem-io`, which sits below the `dem` facade so the facade's examples and downstream projects can use it too).
//!
//! Every file is written to a temporary name in the same directory and renamed into place, so a reader never
//! sees half a file and an interrupted run leaves no truncated output behind.

mod circles;
mod csv;
mod plot;
mod progress;

pub use self::circles::{CirclePanel, CirclePlot};
pub use self::csv::{write_csv, write_csv_columns, CsvWriter};
pub use self::plot::{LinePlot, Series};
pub use self::progress::Progress;
pub use dem_io::vtk;
pub use dem_io::{IoError, VtkSeries};

use crate::error::{ExperimentError, Result};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// The temporary name beside `path` that its content is written to before the rename: `.NAME.tmp-PID`
/// keeps the extension out of the end, and the process id keeps two concurrent runs apart.
/// `keep_extension` puts the extension last instead (`.NAME.tmp-PID.png`), for writers that choose the format
/// from it.
pub(crate) fn temp_path(path: &Path, keep_extension: bool) -> PathBuf {
    let name = path
        .file_name()
        .map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
    let pid = std::process::id();
    let tmp = match (keep_extension, path.extension()) {
        (true, Some(ext)) => {
            let stem = path
                .file_stem()
                .map_or_else(|| "out".into(), |s| s.to_string_lossy().into_owned());
            format!(".{stem}.tmp-{pid}.{}", ext.to_string_lossy())
        }
        _ => format!(".{name}.tmp-{pid}"),
    };
    path.with_file_name(tmp)
}

/// Creates `dir` and its parents if missing.
pub fn create_dir(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| ExperimentError::io(dir, e))
}

/// Writes `path` atomically: `fill` writes the content into a buffered temporary file beside it, which is
/// flushed, synced and renamed onto `path`. The parent directory is created if missing. On any error the
/// temporary file is removed and `path` is left as it was.
pub fn write_atomic(
    path: &Path,
    fill: impl FnOnce(&mut BufWriter<File>) -> std::io::Result<()>,
) -> Result<()> {
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        create_dir(parent)?;
    }
    let tmp = temp_path(path, false);
    let result = (|| {
        let mut w = BufWriter::new(File::create(&tmp)?);
        fill(&mut w)?;
        w.flush()?;
        w.get_ref().sync_all()?;
        drop(w);
        std::fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        ExperimentError::io(path, e)
    })
}

#[cfg(test)]
pub(crate) mod test_dir {
    use std::path::{Path, PathBuf};

    /// A test's scratch directory: removed when the test that holds it ends, unless the test
    /// failed (then it stays for a look). Derefs to its path; hold it in a binding for the
    /// whole test (`let scratch = fresh(..); let dir = scratch.join(..)`), since a temporary
    /// removes the directory at the end of its statement.
    pub struct Fresh(PathBuf);

    impl std::ops::Deref for Fresh {
        type Target = Path;
        fn deref(&self) -> &Path {
            &self.0
        }
    }

    impl AsRef<Path> for Fresh {
        fn as_ref(&self) -> &Path {
            &self.0
        }
    }

    impl Drop for Fresh {
        fn drop(&mut self) {
            if !std::thread::panicking() {
                let _ = std::fs::remove_dir_all(&self.0);
            }
        }
    }

    /// A fresh empty directory under the system temp dir, unique per test name and process.
    pub fn fresh(name: &str) -> Fresh {
        let dir = std::env::temp_dir().join(format!(
            "dem-experiments-test-{}-{name}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Fresh(dir)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn atomic_write_replaces_and_leaves_no_temp() {
        let scratch = test_dir::fresh("atomic");
        let dir = scratch.join("nested");
        let path = dir.join("a.txt");
        write_atomic(&path, |w| w.write_all(b"one")).unwrap();
        write_atomic(&path, |w| w.write_all(b"two")).unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "two");
        let err = write_atomic(&path, |w| {
            w.write_all(b"half")?;
            Err(std::io::Error::other("disk full"))
        });
        assert!(err.is_err());
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "two");
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, ["a.txt"]);
    }

    #[test]
    fn temp_path_keeps_extension_when_asked() {
        let p = Path::new("/x/plot.png");
        let t = temp_path(p, true);
        assert_eq!(t.extension().unwrap(), "png");
        assert_eq!(t.parent().unwrap(), Path::new("/x"));
        assert!(temp_path(p, false)
            .to_string_lossy()
            .contains(".plot.png.tmp-"));
    }
}
