//! Checkpoint and restart of the `calibrate` program at the granularity of one evaluation.
//!
//! A calibration is a sequence of evaluations: each measures one macro property of one material over
//! the seeds (a shear box, an oedometer, a heap or a bulk-density fill per seed, or the density step's
//! ratio iteration per seed). Each evaluation is deterministic given its inputs, and which evaluation
//! comes next depends only on the results so far. So the calibration's state is the list of evaluations
//! done, each with its key (the kind of test and the `Debug` text of its inputs: material, sizes,
//! seeds; `f64`'s `Debug` text is exact) and its result. A [`Journal`] records them; the program saves
//! the list ([`write_checkpoint`]: postcard, through [`dem::write_atomically`]) after an evaluation once
//! `--checkpoint-every` seconds of simulated time (the sub-tests' simulated seconds, summed over seeds
//! and evaluations) have passed since the last checkpoint. A resumed calibration ([`read_checkpoint`])
//! replays the saved evaluations in order, checking each key, instead of running them, and continues:
//! the calibrated values, the statistics and the tables are the same bits as the uninterrupted run's.
//! The steps' wall times are those measured then (a replayed evaluation of statistics carries the wall
//! time of its measurement, [`Stats::wall_seconds`], and [`Journal::replayed_wall_s`] sums them), plus
//! those of the new evaluations; the density step's saved runs carry no wall time, so a replayed density
//! step (and a failed evaluation) reports only the time of the replay. Inside an evaluation
//! there is no checkpoint: a kill loses at most the evaluation under way.

use crate::calibrate::Stats;
use crate::error::{ExperimentError, Result};
use crate::experiment::Experiment;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The density step's result for one seed: (particle density kg/m^3, bulk density kg/m^3,
/// measurements, converged).
pub type DensityRun = (f64, f64, usize, bool);

/// What one evaluation gave.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Outcome {
    /// A macro property's statistics over the seeds.
    Stats(Stats),
    /// The density step's ratio iteration, per seed.
    Density(Vec<DensityRun>),
}

/// One evaluation done: its key, its result (`Err`: the message of a failed run, which the
/// calibration may handle, as the stiffness step does a runaway overlap) and the simulated seconds
/// of its sub-tests (0 for a failed one).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// The kind of test and the `Debug` text of its inputs.
    pub key: String,
    /// The result.
    pub result: std::result::Result<Outcome, String>,
    /// Simulated time of its sub-tests, summed over the seeds, s.
    pub simulated_s: f64,
}

/// Called after each new evaluation with every evaluation so far and their summed simulated time, s.
pub type OnEvaluation<'a> = Box<dyn FnMut(&[Evaluation], f64) -> Result<()> + Send + 'a>;

/// The evaluations of a calibration: replays saved ones, records new ones (module docs).
pub struct Journal<'a> {
    saved: Vec<Evaluation>,
    done: Vec<Evaluation>,
    simulated_s: f64,
    replayed_wall_s: f64,
    on_new: Option<OnEvaluation<'a>>,
}

impl Default for Journal<'_> {
    fn default() -> Self {
        Self::new(Vec::new(), None)
    }
}

impl<'a> Journal<'a> {
    /// A journal that replays `saved` first and calls `on_new` after every evaluation it runs.
    pub fn new(saved: Vec<Evaluation>, on_new: Option<OnEvaluation<'a>>) -> Self {
        Self {
            saved,
            done: Vec::new(),
            simulated_s: 0.0,
            replayed_wall_s: 0.0,
            on_new,
        }
    }

    /// Every evaluation so far.
    pub fn evaluations(&self) -> &[Evaluation] {
        &self.done
    }

    /// Evaluations replayed from the checkpoint so far.
    pub fn replayed(&self) -> usize {
        self.done.len().min(self.saved.len())
    }

    /// Simulated time of the evaluations so far, s.
    pub fn simulated_s(&self) -> f64 {
        self.simulated_s
    }

    /// Wall time, s, that the evaluations replayed so far took when they were measured: the sum of
    /// their [`Stats::wall_seconds`] (a density evaluation carries none). A step's wall time is its
    /// own clock plus the growth of this sum while it ran.
    pub fn replayed_wall_s(&self) -> f64 {
        self.replayed_wall_s
    }

    /// Evaluation `key`: the saved one at this position if there is one (its key must be `key`:
    /// otherwise the checkpoint is of another calibration, refused naming `--resume`), else `run`'s
    /// result (outcome, simulated seconds), recorded. A failed run (exit status 1) is recorded too, and
    /// returned as that error; another error is returned without being recorded.
    pub fn measure(
        &mut self,
        key: String,
        run: impl FnOnce() -> Result<(Outcome, f64)>,
    ) -> Result<Outcome> {
        let i = self.done.len();
        let e = if let Some(saved) = self.saved.get(i) {
            if saved.key != key {
                return Err(ExperimentError::bad_flag(
                    "--resume",
                    "the checkpoint",
                    format!(
                        "its evaluation {} is '{}', this calibration's is '{key}': not the same calibration",
                        i + 1,
                        saved.key
                    ),
                ));
            }
            if let Ok(Outcome::Stats(st)) = &saved.result {
                self.replayed_wall_s += st.wall_seconds;
            }
            saved.clone()
        } else {
            let (result, simulated_s) = match run() {
                Ok((o, s)) => (Ok(o), s),
                Err(ExperimentError::RunFailed(msg)) => (Err(msg), 0.0),
                Err(e) => return Err(e),
            };
            Evaluation {
                key,
                result,
                simulated_s,
            }
        };
        let fresh = i >= self.saved.len();
        self.simulated_s += e.simulated_s;
        let result = e.result.clone();
        self.done.push(e);
        if fresh {
            if let Some(f) = self.on_new.as_mut() {
                f(&self.done, self.simulated_s)?;
            }
        }
        result.map_err(ExperimentError::RunFailed)
    }

    /// [`Journal::stats`] of several evaluations at once: `keys[k]` measured by `run(k)`. The
    /// saved ones are replayed in order; the rest run in parallel (on the rayon pool) and are then
    /// recorded in the order of `keys`, so the journal, and a checkpoint of it, is the one the
    /// one-at-a-time calls would write. The parallel runs' wall times overlap: a resumed step's
    /// clock ([`StepClock`]) adds each replayed one's, so it reads longer than the step took.
    pub fn stats_par(
        &mut self,
        keys: Vec<String>,
        run: impl Fn(usize) -> Result<(Stats, f64)> + Sync,
    ) -> Result<Vec<Stats>> {
        use rayon::prelude::*;
        let saved = self
            .saved
            .len()
            .saturating_sub(self.done.len())
            .min(keys.len());
        let mut keys = keys.into_iter().enumerate();
        let mut out = Vec::new();
        for (k, key) in keys.by_ref().take(saved) {
            out.push(self.stats(key, || run(k))?);
        }
        let rest: Vec<(usize, String)> = keys.collect();
        let runs: Vec<Result<(Stats, f64)>> = rest.par_iter().map(|(k, _)| run(*k)).collect();
        for ((_, key), r) in rest.into_iter().zip(runs) {
            out.push(self.stats(key, || r)?);
        }
        Ok(out)
    }

    /// [`Journal::measure`] of an evaluation that gives statistics.
    pub fn stats(
        &mut self,
        key: String,
        run: impl FnOnce() -> Result<(Stats, f64)>,
    ) -> Result<Stats> {
        match self.measure(key, || run().map(|(s, t)| (Outcome::Stats(s), t)))? {
            Outcome::Stats(s) => Ok(s),
            other => Err(ExperimentError::run_failed(format!(
                "--resume: a saved evaluation holds {other:?}, not statistics"
            ))),
        }
    }
}

/// The wall clock of a calibration step, s: its own elapsed time plus the wall time the evaluations
/// replayed while it ran took when they were measured ([`Journal::replayed_wall_s`]), so that a resumed
/// calibration reports the steps' times as the uninterrupted run would have.
pub struct StepClock {
    start: std::time::Instant,
    replayed_s: f64,
}

impl StepClock {
    /// Starts the clock of a step that will measure through `journal`.
    pub fn start(journal: &Journal) -> Self {
        Self {
            start: std::time::Instant::now(),
            replayed_s: journal.replayed_wall_s(),
        }
    }

    /// The step's wall time so far, s.
    pub fn seconds(&self, journal: &Journal) -> f64 {
        self.start.elapsed().as_secs_f64() + (journal.replayed_wall_s() - self.replayed_s)
    }
}

/// Marks a calibration checkpoint file.
const MAGIC: &str = "dem-experiments calibrate checkpoint";

/// Layout version of [`write_checkpoint`]'s files; another version is refused.
pub const CALIBRATION_CHECKPOINT_VERSION: u32 = 1;

#[derive(Debug, Serialize, Deserialize)]
struct File {
    magic: String,
    version: u32,
    inputs: String,
    evaluations: Vec<Evaluation>,
}

/// Writes `evaluations` (with the run's `inputs`, see [`crate::experiment::run_inputs`]) to
/// `checkpoint_evalNNNNNN.ckpt` in the output directory (NNNNNN: the number of evaluations, so the
/// names sort in order), atomically, and records the file. Returns its path.
pub fn write_checkpoint(
    exp: &mut Experiment,
    inputs: &str,
    evaluations: &[Evaluation],
) -> Result<PathBuf> {
    let file = File {
        magic: MAGIC.into(),
        version: CALIBRATION_CHECKPOINT_VERSION,
        inputs: inputs.into(),
        evaluations: evaluations.to_vec(),
    };
    let bytes = postcard::to_stdvec(&file)
        .map_err(|e| ExperimentError::run_failed(format!("checkpoint: encoding: {e}")))?;
    let name = format!("checkpoint_eval{:06}.ckpt", evaluations.len());
    let path = exp.path(&name);
    dem::write_atomically(&path, &bytes)
        .map_err(|e| ExperimentError::run_failed(format!("checkpoint: {e}")))?;
    exp.record_file(&name);
    Ok(path)
}

/// The evaluations of the calibration checkpoint `path`, written with `inputs`. A file that is no
/// calibration checkpoint, of another layout version or written with other inputs is refused naming
/// `--resume` and the file (exit status 2).
pub fn read_checkpoint(path: &Path, inputs: &str) -> Result<Vec<Evaluation>> {
    let bad = |why: String| ExperimentError::bad_flag("--resume", path.display(), why);
    let bytes = std::fs::read(path).map_err(|e| bad(e.to_string()))?;
    let file: File = postcard::from_bytes(&bytes)
        .ok()
        .filter(|f: &File| f.magic == MAGIC)
        .ok_or_else(|| bad("not a checkpoint of calibrate".into()))?;
    if file.version != CALIBRATION_CHECKPOINT_VERSION {
        return Err(bad(format!(
            "checkpoint layout version {} (this build reads {CALIBRATION_CHECKPOINT_VERSION})",
            file.version
        )));
    }
    if file.inputs != inputs {
        return Err(bad(crate::experiment::other_inputs(&file.inputs, inputs)));
    }
    Ok(file.evaluations)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stats(v: f64) -> (Stats, f64) {
        (Stats::of(vec![v, v + 1.0], 0.0), 0.5)
    }

    /// `stats_par` replays the saved prefix without running it, runs the rest, and leaves the
    /// journal the one-at-a-time calls write (same keys, results and order), so a checkpoint
    /// resumes either way; a saved evaluation of another key is refused naming `--resume`.
    #[test]
    fn parallel_evaluations_journal_as_one_at_a_time() {
        let run = |k: usize| Ok(stats(10.0 * k as f64));
        let keys = || vec!["a".to_string(), "b".to_string(), "c".to_string()];
        let mut one = Journal::default();
        for (k, key) in keys().into_iter().enumerate() {
            one.stats(key, || run(k)).unwrap();
        }
        let mut par = Journal::default();
        let v = par.stats_par(keys(), run).unwrap();
        assert_eq!(par.evaluations(), one.evaluations());
        assert_eq!(
            v.iter().map(|s| s.median).collect::<Vec<_>>(),
            [0.5, 10.5, 20.5]
        );
        let saved = one.evaluations()[..1].to_vec();
        let mut resumed = Journal::new(saved.clone(), None);
        let v = resumed
            .stats_par(keys(), |k| {
                assert!(k > 0, "the saved evaluation ran");
                run(k)
            })
            .unwrap();
        assert_eq!((resumed.replayed(), v.len()), (1, 3));
        assert_eq!(resumed.evaluations(), one.evaluations());
        let mut other = Journal::new(saved, None);
        let e = other
            .stats_par(vec!["x".into(), "b".into()], run)
            .unwrap_err();
        assert!(e.to_string().contains("--resume"), "{e}");
    }

    /// A step's clock counts the wall time a replayed evaluation took when it was measured (its
    /// statistics' `wall_seconds`, here 100 s and 20 s), once each, and nothing for a failed one or for
    /// one run now beyond its own (sub-second) time.
    #[test]
    fn step_clock_counts_the_replayed_measurements_wall_time() {
        let mut first = Journal::default();
        first
            .stats("a".into(), || Ok((Stats::of(vec![1.0], 100.0), 0.5)))
            .unwrap();
        first
            .stats("b".into(), || Err(ExperimentError::run_failed("overlap")))
            .unwrap_err();
        first
            .stats("c".into(), || Ok((Stats::of(vec![2.0], 20.0), 0.5)))
            .unwrap();
        let mut j = Journal::new(first.evaluations().to_vec(), None);
        let outer = StepClock::start(&j);
        j.stats("a".into(), || panic!("replayed")).unwrap();
        let inner = StepClock::start(&j);
        j.stats("b".into(), || panic!("replayed")).unwrap_err();
        j.stats("c".into(), || panic!("replayed")).unwrap();
        j.stats("d".into(), || Ok((Stats::of(vec![3.0], 7.0), 0.5)))
            .unwrap();
        assert_eq!(j.replayed_wall_s(), 120.0);
        let (o, i) = (outer.seconds(&j), inner.seconds(&j));
        assert!((120.0..121.0).contains(&o), "{o}");
        assert!((20.0..21.0).contains(&i), "{i}");
    }

    /// Replay: the saved evaluations are returned (not run) while the keys match, a failed one as its
    /// error; the next one runs and reaches the hook; a different key is refused naming `--resume`.
    #[test]
    fn replays_saved_evaluations_then_runs_and_refuses_another_path() {
        let mut first = Journal::default();
        first.stats("a".into(), || Ok(stats(1.0))).unwrap();
        let e = first
            .stats("b".into(), || Err(ExperimentError::run_failed("overlap")))
            .unwrap_err();
        assert_eq!(e.exit_code(), 1);
        let saved = first.evaluations().to_vec();
        assert_eq!(saved.len(), 2);
        let mut seen = Vec::new();
        let mut j = Journal::new(
            saved.clone(),
            Some(Box::new(|e: &[Evaluation], t: f64| {
                seen.push((e.len(), t));
                Ok(())
            })),
        );
        let a = j.stats("a".into(), || panic!("replayed, not run")).unwrap();
        assert_eq!(a, stats(1.0).0);
        let e = j
            .stats("b".into(), || panic!("replayed, not run"))
            .unwrap_err();
        assert!(e.to_string().contains("overlap"), "{e}");
        j.stats("c".into(), || Ok(stats(3.0))).unwrap();
        assert_eq!(j.replayed(), 2);
        drop(j);
        assert_eq!(seen, [(3, 1.0)]);
        let mut other = Journal::new(saved, None);
        let e = other.stats("x".into(), || Ok(stats(0.0))).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("--resume"), "{e}");
    }
}
