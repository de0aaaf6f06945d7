//! [`Experiment`]: the run context a program works in, and [`run_main`], which maps its outcome to the
//! contract's exit statuses and last stdout line.

use crate::cli::CommonArgs;
use crate::error::{ExperimentError, Result};
use crate::fidelity::Fidelity;
use crate::output::{CsvWriter, LinePlot, Progress, VtkSeries};
use crate::report::Report;
use dem::dem_contact::ContactLaw;
use dem::{World, WorldState};
use dem_core::Dim;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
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
    dim: Option<u8>,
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
            dim: common.dim,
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

    /// The dimension of the run, for the report of a failed run (set by [`Experiment::report`] and the
    /// checkpoint calls; `--dim` before that).
    pub fn set_dim(&mut self, dim: u8) {
        self.dim = Some(dim);
    }

    /// Writes `report.json` for a run that stopped with `error`: the common fields, `status: "failed"`, the
    /// error's text, the files written so far (CSV, VTK, checkpoints: they stay on disk) and the wall time;
    /// `dim` is 0 if the program failed before it knew its dimension. Returns its path.
    pub fn finish_failed(&self, error: &ExperimentError) -> Result<PathBuf> {
        let mut r = Report::from_common(self.name.clone(), self.dim.unwrap_or(0), &self.common);
        r.threads = self.threads;
        r.files = self.files.clone();
        r.status = Some("failed".into());
        r.error = Some(error.to_string());
        r.wall_seconds = crate::clock::wall_seconds();
        let path = self.path(crate::report::REPORT_FILE);
        let json = r.to_json();
        crate::output::write_atomic(&path, |w| {
            w.write_all(json.as_bytes())?;
            w.write_all(b"\n")
        })?;
        Ok(path)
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

    /// Writes a program checkpoint after the world's current step: the [`World`]'s state plus the program's
    /// `protocol` state (phase, loop counters, the series recorded so far), with `inputs` (see
    /// [`run_inputs`]) so that a resume with other inputs is refused. Binary (postcard), written to
    /// [`Experiment::checkpoint_path`] (`checkpoint_stepNNNNNNNNNN.ckpt`) through a temporary file and a
    /// rename ([`dem::write_atomically`]): a kill mid-write leaves the previous checkpoints intact. Records
    /// the file and returns its path.
    pub fn save_checkpoint<D: Dim, L: ContactLaw<D>, P: Serialize>(
        &mut self,
        world: &mut World<D, L>,
        inputs: &str,
        protocol: &P,
    ) -> Result<PathBuf> {
        let step = world.steps();
        self.save_checkpoint_at(world, inputs, protocol, step)
    }

    /// [`Experiment::save_checkpoint`] named after the program's own step count `step` (the name's
    /// `NNNNNNNNNN`) instead of the world's: for a program whose runs go through several worlds, each
    /// starting at step 0 (the density iterations of `bulk_density`), so that names neither collide
    /// nor leave time order.
    pub fn save_checkpoint_at<D: Dim, L: ContactLaw<D>, P: Serialize>(
        &mut self,
        world: &mut World<D, L>,
        inputs: &str,
        protocol: &P,
        step: u64,
    ) -> Result<PathBuf> {
        let encode = |what: &str, e: postcard::Error| {
            ExperimentError::run_failed(format!("checkpoint: encoding the {what}: {e}"))
        };
        self.dim = Some(D::N as u8);
        let state = world
            .state()
            .map_err(|e| ExperimentError::run_failed(format!("checkpoint: {e}")))?;
        let file = ProgramCheckpoint {
            magic: CHECKPOINT_MAGIC.into(),
            version: PROGRAM_CHECKPOINT_VERSION,
            experiment: self.name.clone(),
            inputs: inputs.to_string(),
            step: world.steps(),
            time_s: world.time(),
            world: postcard::to_stdvec(&state).map_err(|e| encode("world", e))?,
            protocol: postcard::to_stdvec(protocol).map_err(|e| encode("protocol", e))?,
        };
        let bytes = postcard::to_stdvec(&file).map_err(|e| encode("file", e))?;
        let path = self.checkpoint_path(step, "ckpt");
        dem::write_atomically(&path, &bytes)
            .map_err(|e| ExperimentError::run_failed(format!("checkpoint: {e}")))?;
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        self.record_file(&name);
        Ok(path)
    }

    /// The checkpoint of `--resume`, if given: the world state to [`World::restore`] into the program's
    /// rebuilt scene, and the program's protocol state. A file that is no checkpoint, or one of another
    /// program, is refused naming `--resume` and the file (exit status 2); one written with other `inputs`
    /// too, saying which differ (exit status 2: the flag's value does not fit the other flags' run).
    pub fn resume<D: Dim, H, P>(&self, inputs: &str) -> Result<Option<Resumed<D, H, P>>>
    where
        H: Serialize + DeserializeOwned,
        P: DeserializeOwned,
    {
        let Some(path) = self.common.resume.as_ref() else {
            return Ok(None);
        };
        let bad = |why: String| ExperimentError::bad_flag("--resume", path.display(), why);
        let bytes = std::fs::read(path).map_err(|e| bad(e.to_string()))?;
        let file: ProgramCheckpoint = postcard::from_bytes(&bytes)
            .ok()
            .filter(|f: &ProgramCheckpoint| f.magic == CHECKPOINT_MAGIC)
            .ok_or_else(|| bad("not a checkpoint of an experiment program".into()))?;
        if file.version != PROGRAM_CHECKPOINT_VERSION {
            return Err(bad(format!(
                "checkpoint layout version {} (this build reads {PROGRAM_CHECKPOINT_VERSION})",
                file.version
            )));
        }
        if file.experiment != self.name {
            return Err(bad(format!(
                "a checkpoint of '{}', not of '{}'",
                file.experiment, self.name
            )));
        }
        if file.inputs != inputs {
            return Err(bad(other_inputs(&file.inputs, inputs)));
        }
        let world = postcard::from_bytes(&file.world)
            .map_err(|e| bad(format!("world state unreadable: {e}")))?;
        let protocol = postcard::from_bytes(&file.protocol)
            .map_err(|e| bad(format!("program state unreadable: {e}")))?;
        Ok(Some(Resumed {
            step: file.step,
            time_s: file.time_s,
            world,
            protocol,
        }))
    }

    /// When to write checkpoints from simulated time `now` (s) on: every `--checkpoint-every` seconds
    /// counted from `origin` (the time the checkpointed phase started). None without the flag.
    pub fn checkpoint_schedule(&self, origin: f64, now: f64) -> CheckpointSchedule {
        CheckpointSchedule::new(self.common.checkpoint_every, origin, now)
    }

    /// The schedule of a phase that follows a fill which is not checkpointed itself (`origin`, s: the
    /// phase's start): a fresh run (`resumed_at = None`) is first due at `origin`, so its first checkpoint
    /// keeps the finished fill ([`CheckpointSchedule::from_origin`]); a run resumed from a checkpoint at
    /// `resumed_at` (s) one period after that ([`CheckpointSchedule::new`]).
    pub fn checkpoint_schedule_after_fill(
        &self,
        origin: f64,
        resumed_at: Option<f64>,
    ) -> CheckpointSchedule {
        let every = self.common.checkpoint_every;
        match resumed_at {
            None => CheckpointSchedule::from_origin(every, origin),
            Some(now) => CheckpointSchedule::new(every, origin, now),
        }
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

/// Why a `--resume` checkpoint written with the inputs `has` does not fit the flags' inputs `gives`: the
/// first field that differs (when the inputs are a `Debug` rendering with fields), then both in full.
pub(crate) fn other_inputs(has: &str, gives: &str) -> String {
    let which = first_field_difference(has, gives)
        .map(|(field, h, g)| format!("`{field}` is {h} in the checkpoint and {g} from the flags; "))
        .unwrap_or_default();
    format!(
        "the checkpoint was written with other inputs: {which}it has {has}, the flags give {gives}"
    )
}

/// The first field whose value differs between two `Debug` renderings of the same type (`Name { a: 1, b:
/// Some(2.0) }`): its name and the two values, or `None` when the difference is not inside a `field: value`
/// (two unstructured strings) or when that field's values agree (the difference lies after it). For the
/// `--resume` refusal, so that it names the flag that differs before the whole inputs of both runs.
pub(crate) fn first_field_difference(has: &str, gives: &str) -> Option<(String, String, String)> {
    let mut at = has
        .bytes()
        .zip(gives.bytes())
        .position(|(a, b)| a != b)
        .unwrap_or(has.len().min(gives.len()));
    // back to a character boundary (the strings agree up to `at`, so it is one in both)
    while !has.is_char_boundary(at) {
        at -= 1;
    }
    // the field: the identifier before the last `: ` that starts at or before the difference
    let colon = has[..at].rfind(": ")?;
    let name_start = has[..colon]
        .rfind(|c: char| !(c.is_alphanumeric() || c == '_'))
        .map_or(0, |k| k + 1);
    let field = &has[name_start..colon];
    if field.is_empty() {
        return None;
    }
    // the value: from after `: ` to the `,` or closing bracket that ends it at its own depth
    let value = |s: &str| -> String {
        let v = &s[colon + 2..];
        let mut depth = 0i32;
        let end = v
            .char_indices()
            .find(|&(_, c)| {
                match c {
                    '(' | '[' | '{' => depth += 1,
                    ')' | ']' | '}' => depth -= 1,
                    _ => {}
                }
                depth < 0 || (depth == 0 && c == ',')
            })
            .map_or(v.len(), |(k, _)| k);
        v[..end].trim().to_string()
    };
    let (h, g) = (value(has), value(gives));
    (h != g).then(|| (field.to_string(), h, g))
}

/// Copies the VTK files of `frames` (time, particle file, wall file; under `vtk/`) written before the
/// checkpoint of `--resume` from that checkpoint's directory into this run's `vtk/`, where they are
/// missing, so that the resumed run's `.pvd` series lists files that are there. Nothing without `--resume`.
pub fn copy_resumed_frames(
    exp: &Experiment,
    frames: &[(f64, String, Option<String>)],
) -> Result<()> {
    let Some(from) = exp.common().resume.as_ref().and_then(|p| p.parent()) else {
        return Ok(());
    };
    for f in frames {
        for name in std::iter::once(&f.1).chain(f.2.iter()) {
            let (src, dst) = (from.join("vtk").join(name), exp.path("vtk").join(name));
            if src.is_file() && !dst.exists() {
                crate::output::create_dir(&exp.path("vtk"))?;
                std::fs::copy(&src, &dst).map_err(|e| ExperimentError::io(&dst, e))?;
            }
        }
    }
    Ok(())
}

/// A VTK frame as a program checkpoint keeps it: simulated time (s), particle file, wall file
/// (names under `vtk/`, as [`dem_io::Frame`]).
pub type SavedFrame = (f64, String, Option<String>);

/// The VTK frames a program checkpoint holds.
pub type SavedFrames = Vec<SavedFrame>;

/// The frames `vtk` has written, for a program checkpoint.
pub fn saved_frames(vtk: &VtkSeries) -> SavedFrames {
    vtk.frames()
        .iter()
        .map(|f| (f.time_s, f.particles.clone(), f.walls.clone()))
        .collect()
}

/// The VTK series `name` in `out_dir/vtk`, continued after `frames` (those of the checkpoint of
/// `--resume`, copied from its directory by [`copy_resumed_frames`]; none for a fresh run).
pub fn continued_vtk_series(
    exp: &Experiment,
    name: &str,
    frames: &[SavedFrame],
) -> Result<VtkSeries> {
    copy_resumed_frames(exp, frames)?;
    vtk_series_after(exp, name, frames)
}

/// The series `vtk/NAME.pvd` of this run, continuing after the `frames` of a checkpoint (none in a fresh
/// run); the caller copies the frames' files ([`copy_resumed_frames`]).
pub fn vtk_series_after(exp: &Experiment, name: &str, frames: &[SavedFrame]) -> Result<VtkSeries> {
    let frames = frames
        .iter()
        .map(|f| dem_io::Frame {
            time_s: f.0,
            particles: f.1.clone(),
            walls: f.2.clone(),
        })
        .collect();
    Ok(VtkSeries::new(exp.path("vtk"), name)?.with_frames(frames))
}

/// Marks a program checkpoint file (so that another file given to `--resume` is named as such).
const CHECKPOINT_MAGIC: &str = "dem-experiments checkpoint";

/// Layout version of [`Experiment::save_checkpoint`]'s files; another version is refused.
pub const PROGRAM_CHECKPOINT_VERSION: u32 = 1;

/// What a program checkpoint file holds (postcard).
#[derive(Debug, Serialize, Deserialize)]
struct ProgramCheckpoint {
    magic: String,
    version: u32,
    experiment: String,
    inputs: String,
    step: u64,
    time_s: f64,
    /// postcard of the [`WorldState`].
    world: Vec<u8>,
    /// postcard of the program's protocol state.
    protocol: Vec<u8>,
}

/// A checkpoint read back by [`Experiment::resume`].
#[derive(Debug)]
pub struct Resumed<D: Dim, H: Serialize + DeserializeOwned, P> {
    /// The world's step count at the checkpoint.
    pub step: u64,
    /// The world's simulated time at the checkpoint, s.
    pub time_s: f64,
    /// The world's state, for [`World::restore`].
    pub world: WorldState<D, H>,
    /// The program's protocol state.
    pub protocol: P,
}

/// What [`start_protocol`] gives: the resume key, the checkpoint to continue from, the progress bar.
pub type ProtocolStart<D, H, P> = (String, Option<Resumed<D, H, P>>, Progress);

/// The start of a library test that may run under a program or silently (`exp` = `None`, as the
/// calibration calls it): the resume key of its inputs `key` ([`run_inputs`]; empty without an
/// experiment), the checkpoint to continue from (only with an experiment given `--resume`), and a
/// progress bar of `total` steps showing `message` (hidden without an experiment).
pub fn start_protocol<D, H, P>(
    exp: Option<&Experiment>,
    key: &impl std::fmt::Debug,
    total: u64,
    message: &str,
) -> Result<ProtocolStart<D, H, P>>
where
    D: Dim,
    H: Serialize + DeserializeOwned,
    P: DeserializeOwned,
{
    let Some(e) = exp else {
        return Ok((String::new(), None, Progress::hidden(total)));
    };
    let inputs = run_inputs(e.common(), key);
    let resumed = e.resume::<D, H, P>(&inputs)?;
    Ok((inputs, resumed, e.progress(total, message)))
}

/// The inputs that determine a run, as text, for [`Experiment::save_checkpoint`] and
/// [`Experiment::resume`]: `program` (a program's own flags, `Debug`-formatted, with the scene they
/// resolve to where the program passes it, so that changed defaults refuse an old checkpoint) with the
/// common flags that do not change the results (`--out`, `--threads`, `--quiet`, `--checkpoint-every`,
/// `--resume`) left out.
pub fn run_inputs(common: &CommonArgs, program: &impl std::fmt::Debug) -> String {
    format!(
        "fidelity {:?}, seed {}, dim {:?}; {program:?}",
        common.fidelity, common.seed, common.dim
    )
}

/// When a checkpoint is due: every `every` seconds of simulated time after `origin`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CheckpointSchedule {
    every: Option<f64>,
    next: f64,
}

impl CheckpointSchedule {
    /// The schedule `origin + k every` (k = 1, 2, ...), from the first time after `now` on (a resumed run
    /// passes its checkpoint's time, so the one it resumed from is not written again). `every = None`:
    /// never due.
    pub fn new(every: Option<f64>, origin: f64, now: f64) -> Self {
        let next = every.map_or(f64::INFINITY, |e| {
            let k = ((now - origin) / e).floor().max(0.0) + 1.0;
            origin + k * e
        });
        Self { every, next }
    }

    /// The schedule `origin + k every` (k = 0, 1, 2, ...): the first one is due at `origin` itself. For
    /// a fresh run whose phase before `origin` (a fill) is not checkpointed: its first checkpoint keeps
    /// that phase's result as soon as it is done. `every = None`: never due.
    pub fn from_origin(every: Option<f64>, origin: f64) -> Self {
        let next = every.map_or(f64::INFINITY, |_| origin);
        Self { every, next }
    }

    /// Whether a checkpoint is due at simulated time `t` (s); if so, the next one is scheduled after `t`.
    pub fn due(&mut self, t: f64) -> bool {
        match self.every {
            Some(e) if t >= self.next => {
                while self.next <= t {
                    self.next += e;
                }
                true
            }
            _ => false,
        }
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
    let error = match outcome {
        Ok(Ok(report)) => return exp.finish(report),
        Ok(Err(e)) => e,
        Err(panic) => {
            let msg = panic
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            ExperimentError::RunFailed(format!("panicked: {msg}"))
        }
    };
    if error.exit_code() == 1 {
        // a failed run keeps what it wrote and says so; the error stays the outcome
        if let Err(e) = exp.finish_failed(&error) {
            eprintln!("warning: the failed run's report could not be written: {e}");
        }
    }
    Err(error)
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
mod field_difference_tests {
    use super::first_field_difference;

    /// The field and both values, for a difference inside a nested value, at the end, and in a
    /// field whose value is a struct; `None` where no `field: value` holds the difference.
    #[test]
    fn the_first_differing_field_is_named_with_both_values() {
        let has = "Cli { common: Common { seed: 1 }, bed_length_mm: Some(1850.0), teeth: true }, Spec { bed: DVec3(1.85, 0.45) }";
        let gives = "Cli { common: Common { seed: 1 }, bed_length_mm: Some(1800.0), teeth: true }, Spec { bed: DVec3(1.8, 0.45) }";
        assert_eq!(
            first_field_difference(has, gives),
            Some((
                "bed_length_mm".into(),
                "Some(1850.0)".into(),
                "Some(1800.0)".into()
            ))
        );
        assert_eq!(
            first_field_difference("A { x: 1, y: 2 }", "A { x: 1, y: 3 }"),
            Some(("y".into(), "2".into(), "3".into()))
        );
        assert_eq!(
            first_field_difference("A { p: P { q: 1 } }", "A { p: P { q: 2 } }"),
            Some(("q".into(), "1".into(), "2".into()))
        );
        assert_eq!(
            first_field_difference("A { p: [1, 2], z: 0 }", "A { p: [1, 3], z: 0 }"),
            Some(("p".into(), "[1, 2]".into(), "[1, 3]".into()))
        );
        assert_eq!(first_field_difference("inputs A", "inputs B"), None);
        // past the last field's value: no field to name
        assert_eq!(
            first_field_difference("A { x: 1 }, Spec(2)", "A { x: 1 }, Spec(3)"),
            None
        );
        // a difference inside a multi-byte character
        assert_eq!(
            first_field_difference("A { unit: \"°C\" }", "A { unit: \"±C\" }"),
            Some(("unit".into(), "\"°C\"".into(), "\"±C\"".into()))
        );
    }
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

    /// An empty 3D world with one material, glass (2500 kg/m^3, k = 1e5 N/m).
    fn glass_world() -> (
        World<dem_core::D3, dem::dem_contact::LinearSpringDashpot>,
        dem_core::MaterialId,
    ) {
        use dem::prelude::*;
        let mut mats = MaterialTable::new();
        let m = mats
            .add(
                Material::new("glass", 2500.0)
                    .and_then(|x| x.with_stiffness(1e5, 1e5))
                    .unwrap(),
            )
            .unwrap();
        let w = World::new(LinearSpringDashpot::new(), mats, WorldConfig::default()).unwrap();
        (w, m)
    }

    /// `new` is first due one period after the origin (after `now` on a resume); `from_origin` at the
    /// origin itself, then every period; without a period neither is ever due.
    #[test]
    fn checkpoint_schedules_start_where_they_say() {
        let mut fresh = CheckpointSchedule::new(Some(0.5), 2.0, 2.0);
        assert!(!fresh.due(2.0) && !fresh.due(2.4) && fresh.due(2.5) && !fresh.due(2.6));
        let mut resumed = CheckpointSchedule::new(Some(0.5), 2.0, 3.0);
        assert!(!resumed.due(3.0) && !resumed.due(3.4) && resumed.due(3.5));
        let mut origin = CheckpointSchedule::from_origin(Some(0.5), 2.0);
        assert!(!origin.due(1.9) && origin.due(2.0) && !origin.due(2.0) && !origin.due(2.4));
        assert!(origin.due(2.5));
        let mut never = CheckpointSchedule::from_origin(None, 2.0);
        assert!(!never.due(2.0) && !never.due(1e9));
    }

    #[test]
    fn run_writes_report_with_files_and_common_fields() {
        let scratch = test_dir::fresh("run");
        let dir = scratch.join("out");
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
        // a failed run writes a report saying so
        let r = Report::read(dir.join("report.json")).unwrap();
        assert_eq!(r.status.as_deref(), Some("failed"));
        assert!(r.error.unwrap().contains("overlap runaway"));
        // a bad flag is no run: no report
        let dir2 = test_dir::fresh("run-err-flag");
        let e = run("impact", &common(&dir2), |_| -> Result<Report> {
            Err(ExperimentError::bad_flag("--radius", -1, "must be > 0"))
        })
        .unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(!dir2.join("report.json").exists());
    }

    /// An injected blow-up: a particle's velocity set to NaN after step 5 of a run. The run stops with an
    /// error naming the step and the particle (exit status 1); the CSV and the checkpoint written before it
    /// stay on disk, and `report.json` says `status: "failed"`, gives the error and lists both files.
    #[test]
    fn a_blow_up_stops_naming_step_and_particle_and_keeps_what_was_written() {
        use dem::prelude::*;
        let scratch = test_dir::fresh("run-blowup");
        let dir = scratch.join("out");
        let e = run("impact", &common(&dir), |exp| {
            let (mut w, m) = glass_world();
            for k in 0..3 {
                w.add_ball(
                    DVec3::new(0.03 * f64::from(k), 0.0, 0.0),
                    DVec3::ZERO,
                    0.01,
                    m,
                )
                .unwrap();
            }
            let mut rows = Vec::new();
            for _ in 0..5 {
                w.step().map_err(ExperimentError::run_failed)?;
                rows.push([w.time(), w.particles.position[1].z]);
            }
            exp.write_csv("series.csv", &["time_s", "z_m"], &rows)?;
            exp.save_checkpoint(&mut w, "inputs", &rows)?;
            w.particles.velocity[1] = DVec3::new(0.0, f64::NAN, 0.0);
            for _ in 0..5 {
                w.step().map_err(ExperimentError::run_failed)?;
            }
            Ok(exp.report(3))
        })
        .unwrap_err();
        assert_eq!(e.exit_code(), 1);
        let msg = e.to_string();
        assert!(
            msg.contains("non-finite") && msg.contains("step 5") && msg.contains("ParticleId(1)"),
            "{msg}"
        );
        let r = Report::read(dir.join("report.json")).unwrap();
        assert_eq!(r.status.as_deref(), Some("failed"));
        assert_eq!(r.error.as_deref(), Some(msg.as_str()));
        assert_eq!(r.dim, 3);
        assert_eq!(r.files.len(), 2, "{:?}", r.files);
        for f in &r.files {
            assert!(dir.join(f).is_file(), "{f}");
        }
        let csv = std::fs::read_to_string(dir.join("series.csv")).unwrap();
        assert_eq!(csv.lines().count(), 6, "{csv}");
    }

    /// `--resume` given a file that is no program checkpoint, or a checkpoint of another program, or one
    /// written with other inputs: each refused with exit status 2 naming `--resume`, the file and why (the
    /// messages of `docs/bad-input.md`); the right program and inputs read it back (step and time).
    #[test]
    fn resume_refuses_other_files_programs_and_inputs() {
        use dem::prelude::*;
        let dir = test_dir::fresh("run-resume-refusals");
        let (mut w, m) = glass_world();
        w.add_ball(DVec3::ZERO, DVec3::ZERO, 0.01, m).unwrap();
        w.run(3).unwrap();
        let mut exp = Experiment::new("impact", &common(&dir.join("a"))).unwrap();
        let ckpt = exp.save_checkpoint(&mut w, "inputs A", &7u32).unwrap();
        let garbage = dir.join("garbage.ckpt");
        std::fs::write(&garbage, b"not a checkpoint at all").unwrap();
        let resume = |name: &str, file: &Path, inputs: &str| {
            let c = CommonArgs {
                resume: Some(file.to_path_buf()),
                ..common(&dir.join("b"))
            };
            Experiment::new(name, &c)
                .unwrap()
                .resume::<D3, dem::dem_contact::LinearHistory<D3>, u32>(inputs)
        };
        let f = ckpt.display();
        let cases = [
            (
                resume("impact", &garbage, "inputs A").unwrap_err(),
                format!(
                    "invalid value '{}' for '--resume': not a checkpoint of an experiment program",
                    garbage.display()
                ),
            ),
            (
                resume("silo_2d", &ckpt, "inputs A").unwrap_err(),
                format!("invalid value '{f}' for '--resume': a checkpoint of 'impact', not of 'silo_2d'"),
            ),
            (
                resume("impact", &ckpt, "inputs B").unwrap_err(),
                format!(
                    "invalid value '{f}' for '--resume': the checkpoint was written with other inputs: \
                     it has inputs A, the flags give inputs B"
                ),
            ),
        ];
        for (e, want) in cases {
            assert_eq!(e.exit_code(), 2, "{e}");
            assert_eq!(e.to_string(), want);
        }
        // a checkpoint of unstructured inputs against structured flags: no field to name, the plain message
        let e = resume(
            "impact",
            &ckpt,
            "Cli { speed: Some(1.0), bed: Some(1850.0) }",
        )
        .unwrap_err();
        assert!(
            e.to_string().contains("other inputs: it has inputs A"),
            "unstructured inputs keep the plain message: {e}"
        );
        let r = resume("impact", &ckpt, "inputs A").unwrap().unwrap();
        assert_eq!((r.step, r.protocol), (3, 7));
        assert_eq!(r.time_s, w.time());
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
