//! [`Experiment`]: the run context a program works in, and [`run_main`], which maps its outcome to the
//! contract's exit statuses and last stdout line.

use crate::cli::CommonArgs;
use crate::error::{ExperimentError, Result};
use crate::fidelity::Fidelity;
use crate::output::{CsvWriter, LinePlot, Progress};
use crate::report::Report;
use std::io::Write;
use std::path::{Path, PathBuf};

/// What a running experiment program knows about its run: its name, flags, output directory, and the output
/// files it has written, which [`Experiment::finish`] lists in the report.
#[derive(Debug)]
pub struct Experiment {
    name: String,
    common: CommonArgs,
    out_dir: PathBuf,
    threads: usize,
    files: Vec<String>,
}

impl Experiment {
    /// Starts a run: starts the wall clock if nothing did and creates the output directory (`--out`, default
    /// `target/experiments/NAME`). The `--threads` pool is set up by [`run`], not here.
    pub fn new(name: &str, common: &CommonArgs) -> Result<Self> {
        crate::clock::start_clock();
        let out_dir = common.out_dir(name);
        crate::output::create_dir(&out_dir)?;
        let threads = common.threads();
        Ok(Self {
            name: name.to_string(),
            common: common.clone(),
            out_dir,
            threads,
            files: Vec::new(),
        })
    }

    /// The program's name, as in `report.json`'s `experiment`.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The common flags.
    pub fn common(&self) -> &CommonArgs {
        &self.common
    }

    /// `--fidelity`.
    pub fn fidelity(&self) -> Fidelity {
        self.common.fidelity
    }

    /// `--seed`.
    pub fn seed(&self) -> u64 {
        self.common.seed
    }

    /// Worker threads of the pool.
    pub fn threads(&self) -> usize {
        self.threads
    }

    /// `--quiet`.
    pub fn quiet(&self) -> bool {
        self.common.quiet
    }

    /// The output directory.
    pub fn out_dir(&self) -> &Path {
        &self.out_dir
    }

    /// `out_dir/file`.
    pub fn path(&self, file: &str) -> PathBuf {
        self.out_dir.join(file)
    }

    /// A report for this run in dimension `dim`, with `experiment`, `fidelity`, `seed` and `threads` filled in.
    pub fn report(&self, dim: u8) -> Report {
        let mut r = Report::from_common(self.name.clone(), dim, &self.common);
        r.threads = self.threads;
        r
    }

    /// Lists `file` (relative to the output directory) as an output of the run, for a file the program wrote
    /// by other means. The helpers below call it themselves.
    pub fn record_file(&mut self, file: &str) {
        if !self.files.iter().any(|f| f == file) {
            self.files.push(file.to_string());
        }
    }

    /// The files recorded so far.
    pub fn files(&self) -> &[String] {
        &self.files
    }

    /// Writes `out_dir/file` as CSV (see [`crate::output::write_csv`]) and records it.
    pub fn write_csv<R: AsRef<[f64]>>(
        &mut self,
        file: &str,
        header: &[&str],
        rows: impl IntoIterator<Item = R>,
    ) -> Result<PathBuf> {
        let p = crate::output::write_csv(self.path(file), header, rows)?;
        self.record_file(file);
        Ok(p)
    }

    /// Writes `out_dir/file` from columns (see [`crate::output::write_csv_columns`]) and records it.
    pub fn write_csv_columns(
        &mut self,
        file: &str,
        header: &[&str],
        columns: &[&[f64]],
    ) -> Result<PathBuf> {
        let p = crate::output::write_csv_columns(self.path(file), header, columns)?;
        self.record_file(file);
        Ok(p)
    }

    /// Opens `out_dir/file` for writing row by row and records it (the file appears at
    /// [`CsvWriter::finish`]).
    pub fn csv_writer(&mut self, file: &str, header: &[&str]) -> Result<CsvWriter> {
        let w = CsvWriter::create(self.path(file), header)?;
        self.record_file(file);
        Ok(w)
    }

    /// Draws `plot` into `out_dir/file` (a `.png`) and records it.
    pub fn write_plot(&mut self, file: &str, plot: &LinePlot) -> Result<PathBuf> {
        let p = plot.write_png(self.path(file))?;
        self.record_file(file);
        Ok(p)
    }

    /// A progress bar over `total` steps, hidden with `--quiet` or off a terminal.
    pub fn progress(&self, total: u64, message: &str) -> Progress {
        Progress::new(total, message, self.common.quiet)
    }

    /// Where the checkpoint taken after `step` goes: `out_dir/checkpoint_step0000001234.EXT`. The contract
    /// wants `checkpoint` in the name; the zero-padded step makes the names sort in time order.
    pub fn checkpoint_path(&self, step: u64, ext: &str) -> PathBuf {
        self.path(&format!("checkpoint_step{step:010}.{ext}"))
    }

    /// Lists the recorded files in `report`, sets its `wall_seconds` from the program's clock, and writes
    /// `out_dir/report.json`. Returns its path.
    pub fn finish(&self, mut report: Report) -> Result<PathBuf> {
        for f in &self.files {
            report.file(f.clone());
        }
        report.finish(&self.out_dir)
    }
}

/// Runs an experiment program's body and exits the process as the contract says.
///
/// Creates the [`Experiment`] for `name` from the common flags, calls `body`, writes the report it returns
/// with [`Experiment::finish`], prints `report: DIR/report.json` as the last line on stdout and exits 0. On an
/// error it prints `error: ...` on stderr and exits with [`ExperimentError::exit_code`]: 2 for a bad flag, 1
/// otherwise. A panic in `body` (a bug, or an assertion on the state) counts as a failed run: exit 1.
pub fn run_main<F>(name: &str, common: &CommonArgs, body: F) -> !
where
    F: FnOnce(&mut Experiment) -> Result<Report> + Send,
{
    exit_with(run(name, common, body))
}

/// [`run_main`] without the exit: the report's path, or the error. For tests of a program's body.
pub fn run<F>(name: &str, common: &CommonArgs, body: F) -> Result<PathBuf>
where
    F: FnOnce(&mut Experiment) -> Result<Report> + Send,
{
    let mut exp = Experiment::new(name, common)?;
    // A pool of its own rather than rayon's global one: a process (a test binary, a calibration) may run
    // several experiments with different `--threads`, and results do not depend on the count anyway.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(exp.threads.max(1))
        .thread_name(|i| format!("dem-worker-{i}"))
        .build()
        .map_err(|e| ExperimentError::ThreadPool(format!("{} threads: {e}", exp.threads)))?;
    let outcome =
        pool.install(|| std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| body(&mut exp))));
    let report = match outcome {
        Ok(r) => r?,
        Err(panic) => {
            let msg = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            return Err(ExperimentError::RunFailed(format!("panicked: {msg}")));
        }
    };
    exp.finish(report)
}

/// Exits the process for an outcome: on success prints `report: PATH` as the last stdout line and exits 0;
/// on an error prints `error: ...` on stderr and exits 2 or 1.
pub fn exit_with(outcome: Result<PathBuf>) -> ! {
    let code = match outcome {
        Ok(path) => {
            println!("report: {}", path.display());
            0
        }
        Err(e) => {
            eprintln!("error: {e}");
            e.exit_code()
        }
    };
    let _ = std::io::stdout().flush();
    std::process::exit(code)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::test_dir;

    fn common(dir: &Path) -> CommonArgs {
        CommonArgs {
            out: Some(dir.to_path_buf()),
            threads: Some(2),
            fidelity: Fidelity::Quick,
            seed: 9,
            quiet: true,
            ..CommonArgs::default()
        }
    }

    #[test]
    fn run_writes_report_with_files_and_common_fields() {
        let dir = test_dir::fresh("run").join("out");
        let path = run("free_rotation", &common(&dir), |exp| {
            let mut r = exp.report(3);
            r.stepping(10, 1e-3).particles(1);
            exp.write_csv(
                "omega_body.csv",
                &["time_s", "w1_rad_per_s"],
                (0..=10).map(|i| [f64::from(i) * 1e-3, 1.0]),
            )?;
            let p = exp.progress(10, "rotating");
            p.inc(10);
            p.finish();
            r.metric("kinetic_energy_after_j", 0.5);
            Ok(r)
        })
        .unwrap();
        assert_eq!(path, dir.join("report.json"));
        let r = Report::read(&path).unwrap();
        assert_eq!(r.experiment, "free_rotation");
        assert_eq!((r.fidelity, r.seed, r.threads), (Fidelity::Quick, 9, 2));
        assert_eq!(r.files, ["omega_body.csv"]);
        assert!(r.wall_seconds > 0.0);
        assert!((r.simulated_s - 0.01).abs() < 1e-15);
        assert!(dir.join("omega_body.csv").is_file());
    }

    #[test]
    fn errors_and_panics_map_to_exit_codes() {
        let dir = test_dir::fresh("run-err");
        let e = run("impact", &common(&dir), |_| {
            Err(ExperimentError::impossible(
                "dt 1e-3 s above the stable limit 2e-4 s",
            ))
        })
        .unwrap_err();
        assert_eq!(e.exit_code(), 1);
        let e = run("impact", &common(&dir), |_| {
            Err(ExperimentError::bad_flag("--radius", -1, "must be > 0"))
        })
        .unwrap_err();
        assert_eq!(e.exit_code(), 2);
        let e = run("impact", &common(&dir), |_| -> Result<Report> {
            panic!("overlap runaway")
        })
        .unwrap_err();
        assert!(e.to_string().contains("overlap runaway"));
        assert_eq!(e.exit_code(), 1);
        assert!(!dir.join("report.json").exists());
    }

    #[test]
    fn checkpoint_names_sort_and_say_checkpoint() {
        let dir = test_dir::fresh("run-ckpt");
        let exp = Experiment::new("silo_2d", &common(&dir)).unwrap();
        let a = exp.checkpoint_path(99, "bin");
        let b = exp.checkpoint_path(1000, "bin");
        assert!(a
            .file_name()
            .unwrap()
            .to_string_lossy()
            .contains("checkpoint"));
        assert!(a < b);
    }
}
