//! [`Report`]: the `report.json` every experiment program writes, field for field as `CONTRACT.md` fixes it.

use crate::cli::CommonArgs;
use crate::error::{ExperimentError, Result};
use crate::fidelity::Fidelity;
use crate::metric::{debug_assert_metric_name, Metric};
use crate::ordered_map::OrderedMap;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// File name of the report inside the output directory.
pub const REPORT_FILE: &str = "report.json";

/// A published or analytic value a metric is compared with.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Reference {
    /// Name of the metric compared, a key of [`Report::metrics`].
    pub metric: String,
    /// The reference value, in the metric's unit.
    pub value: f64,
    /// `(metric - value) / value`, signed: positive when the simulation is above the reference.
    pub relative_error: f64,
    /// Where the value comes from: `Coetzee & Els 2009, Table 2, experiment, w = 80 mm`, or
    /// `analytic: Hertz contact duration`.
    pub source: String,
}

/// The content of `report.json`. Fields serialise in this order with these names, as the contract fixes.
///
/// Build it with [`crate::Experiment::report`] (which fills `experiment`, `fidelity`, `seed` and `threads` from
/// the flags) or [`Report::new`], record metrics, references and parameters with the chainable builders, and
/// let [`crate::run_main`] (or [`Report::write`]) write it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// The program's name: `silo_2d`, `impact`.
    pub experiment: String,
    /// Dimension of the run, 2 or 3.
    pub dim: u8,
    /// `--fidelity` of the run.
    pub fidelity: Fidelity,
    /// `--seed` of the run.
    pub seed: u64,
    /// Worker threads used.
    pub threads: usize,
    /// Particle count (for clumps: member spheres), at the end of the run.
    pub particles: usize,
    /// Time steps run.
    pub steps: u64,
    /// Time step, s (0 for a program that does not step time).
    pub dt_s: f64,
    /// Simulated time, s.
    pub simulated_s: f64,
    /// Wall time of the whole run, set-up included, s; set when the report is finished.
    pub wall_seconds: f64,
    /// Measured results, in recording order: snake_case names with the unit as suffix.
    pub metrics: OrderedMap<Metric>,
    /// Every published or analytic value the metrics can be compared with; empty where there is none.
    pub references: Vec<Reference>,
    /// Every input that determines the run, so it can be repeated from the report alone.
    pub parameters: OrderedMap<serde_json::Value>,
    /// Output files written, relative to the output directory, `report.json` not included.
    pub files: Vec<String>,
    /// `"failed"` in the report of a run that stopped with an error (exit status 1); absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub status: Option<String>,
    /// The error of a failed run, as printed on stderr; absent otherwise.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

impl Report {
    /// An empty report for `experiment` in dimension `dim`, with the default flags (standard fidelity, seed 1,
    /// one thread) and zero counts.
    pub fn new(experiment: impl Into<String>, dim: u8) -> Self {
        Self {
            experiment: experiment.into(),
            dim,
            fidelity: Fidelity::default(),
            seed: 1,
            threads: 1,
            particles: 0,
            steps: 0,
            dt_s: 0.0,
            simulated_s: 0.0,
            wall_seconds: 0.0,
            metrics: OrderedMap::new(),
            references: Vec::new(),
            parameters: OrderedMap::new(),
            files: Vec::new(),
            status: None,
            error: None,
        }
    }

    /// Like [`Report::new`], with `fidelity`, `seed` and `threads` taken from the common flags.
    pub fn from_common(experiment: impl Into<String>, dim: u8, common: &CommonArgs) -> Self {
        let mut r = Self::new(experiment, dim);
        r.fidelity = common.fidelity;
        r.seed = common.seed;
        r.threads = common.threads();
        r
    }

    /// Sets the particle count.
    pub fn particles(&mut self, n: usize) -> &mut Self {
        self.particles = n;
        self
    }

    /// Sets the step count and time step; the simulated time becomes `steps * dt_s` (change
    /// [`Report::simulated_s`] after if the step was not constant).
    pub fn stepping(&mut self, steps: u64, dt_s: f64) -> &mut Self {
        self.steps = steps;
        self.dt_s = dt_s;
        // Exact for any count a run can reach (< 2^53).
        self.simulated_s = steps as f64 * dt_s;
        self
    }

    /// Records a number metric (replacing one of the same name in place).
    #[track_caller]
    pub fn metric(&mut self, name: &str, value: f64) -> &mut Self {
        debug_assert_metric_name(name);
        self.metrics.insert(name, Metric::Number(value));
        self
    }

    /// Records an array metric: a vector or a time series.
    #[track_caller]
    pub fn metric_array(&mut self, name: &str, values: &[f64]) -> &mut Self {
        debug_assert_metric_name(name);
        self.metrics.insert(name, Metric::Array(values.to_vec()));
        self
    }

    /// Records a metric that is undefined for this run (written as `null`).
    #[track_caller]
    pub fn metric_null(&mut self, name: &str) -> &mut Self {
        debug_assert_metric_name(name);
        self.metrics.insert(name, Metric::Null);
        self
    }

    /// Records a number or `null` from an `Option`: `tangential_restitution` is `None` when undefined.
    #[track_caller]
    pub fn metric_opt(&mut self, name: &str, value: Option<f64>) -> &mut Self {
        debug_assert_metric_name(name);
        self.metrics.insert(name, Metric::from(value));
        self
    }

    /// The metric recorded under `name`.
    pub fn get_metric(&self, name: &str) -> Option<&Metric> {
        self.metrics.get(name)
    }

    /// The number recorded under `name`, if it is a number metric.
    pub fn metric_number(&self, name: &str) -> Option<f64> {
        self.metrics.get(name).and_then(Metric::as_number)
    }

    /// Compares the number metric `metric` with a published or analytic `value` from `source`, appending a
    /// [`Reference`] with `relative_error = (metric - value) / value`.
    ///
    /// Fails with [`ExperimentError::Metric`] if the metric is missing or not a finite number, or if `value` is
    /// zero or not finite (the relative error would not be a number). Record the metric first.
    pub fn add_reference(&mut self, metric: &str, value: f64, source: &str) -> Result<&mut Self> {
        let bad = |reason: String| ExperimentError::Metric {
            name: metric.to_string(),
            reason,
        };
        let measured = match self.metrics.get(metric) {
            None => return Err(bad("no such metric; record it before its reference".into())),
            Some(Metric::Number(v)) if v.is_finite() => *v,
            Some(m) => {
                return Err(bad(format!(
                    "a reference needs a finite number, the metric is {m:?}"
                )))
            }
        };
        if !(value.is_finite() && value != 0.0) {
            return Err(bad(format!(
                "reference value {value} from '{source}' must be finite and non-zero"
            )));
        }
        self.references.push(Reference {
            metric: metric.to_string(),
            value,
            relative_error: (measured - value) / value,
            source: source.to_string(),
        });
        Ok(self)
    }

    /// The relative error of the first reference for `metric`.
    pub fn relative_error(&self, metric: &str) -> Option<f64> {
        self.references
            .iter()
            .find(|r| r.metric == metric)
            .map(|r| r.relative_error)
    }

    /// Records an input parameter: any JSON-convertible value (`f64`, `u64`, `bool`, `&str`, `Vec<f64>`, ...).
    /// Name it like a metric, with the unit as suffix: `opening_m`.
    pub fn parameter(&mut self, name: &str, value: impl Into<serde_json::Value>) -> &mut Self {
        self.parameters.insert(name, value.into());
        self
    }

    /// Records a parameter of any serialisable type (an enum, a struct of settings).
    pub fn parameter_serialized<T: Serialize + ?Sized>(
        &mut self,
        name: &str,
        value: &T,
    ) -> Result<&mut Self> {
        let v = serde_json::to_value(value)
            .map_err(|e| ExperimentError::run_failed(format!("parameter '{name}': {e}")))?;
        self.parameters.insert(name, v);
        Ok(self)
    }

    /// Lists an output file (relative to the output directory), once.
    pub fn file(&mut self, name: impl Into<String>) -> &mut Self {
        let name = name.into();
        if !self.files.contains(&name) {
            self.files.push(name);
        }
        self
    }

    /// Checks what JSON cannot say: every metric, reference and timing number finite (serde_json would write
    /// NaN as `null`, hiding a failed run), and `dim` 2 or 3.
    pub fn validate(&self) -> Result<()> {
        if let Some((name, _)) = self.metrics.iter().find(|(_, m)| !m.is_finite()) {
            return Err(ExperimentError::Metric {
                name: name.to_string(),
                reason: format!("not finite: {:?}", self.metrics.get(name)),
            });
        }
        for (what, v) in [
            ("dt_s", self.dt_s),
            ("simulated_s", self.simulated_s),
            ("wall_seconds", self.wall_seconds),
        ] {
            if !v.is_finite() {
                return Err(ExperimentError::run_failed(format!(
                    "report field {what} is {v}"
                )));
            }
        }
        if !matches!(self.dim, 2 | 3) {
            return Err(ExperimentError::run_failed(format!(
                "report dim is {}, not 2 or 3",
                self.dim
            )));
        }
        Ok(())
    }

    /// The report as pretty-printed JSON.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self)
            .expect("a report always serialises: string keys, plain values")
    }

    /// Validates the report and writes it to `dir/report.json` atomically (temporary file, then rename),
    /// creating `dir`. Returns the path written. `wall_seconds` is written as it is; [`Report::finish`] sets it.
    pub fn write(&self, dir: impl AsRef<Path>) -> Result<PathBuf> {
        self.validate()?;
        let path = dir.as_ref().join(REPORT_FILE);
        let json = self.to_json();
        crate::output::write_atomic(&path, |w| {
            w.write_all(json.as_bytes())?;
            w.write_all(b"\n")
        })?;
        Ok(path)
    }

    /// Sets `wall_seconds` from the program's clock ([`crate::clock::wall_seconds`]) and writes the report.
    pub fn finish(&mut self, dir: impl AsRef<Path>) -> Result<PathBuf> {
        self.wall_seconds = crate::clock::wall_seconds();
        self.write(dir)
    }

    /// Reads a `report.json` back.
    pub fn read(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| ExperimentError::io(path, e))?;
        serde_json::from_str(&text)
            .map_err(|e| ExperimentError::run_failed(format!("{}: {e}", path.display())))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::test_dir;

    fn silo() -> Report {
        let mut r = Report::new("silo_2d", 2);
        r.fidelity = Fidelity::Quick;
        r.threads = 2;
        r.particles(12000).stepping(350_000, 2.0e-6);
        r.wall_seconds = 41.2;
        r.metric("flow_rate_kg_per_s", 29.7)
            .metric_array("mass_vs_time_kg", &[88.1, 86.0]);
        r.add_reference(
            "flow_rate_kg_per_s",
            28.6,
            "Coetzee & Els 2009, Table 2, experiment, w = 80 mm",
        )
        .unwrap();
        r.parameter("opening_m", 0.08);
        r.file("mass_vs_time.csv")
            .file("mass_vs_time.png")
            .file("mass_vs_time.csv");
        r
    }

    #[test]
    fn serialises_in_the_contract_order() {
        let v: serde_json::Value = serde_json::from_str(&silo().to_json()).unwrap();
        let json = silo().to_json();
        let keys = [
            "experiment",
            "dim",
            "fidelity",
            "seed",
            "threads",
            "particles",
            "steps",
            "dt_s",
            "simulated_s",
            "wall_seconds",
            "metrics",
            "references",
            "parameters",
            "files",
        ];
        let positions: Vec<usize> = keys
            .iter()
            .map(|k| json.find(&format!("\"{k}\"")).unwrap())
            .collect();
        assert!(positions.windows(2).all(|w| w[0] < w[1]), "{json}");
        assert_eq!(v.as_object().unwrap().len(), keys.len());
        assert_eq!(v["experiment"], "silo_2d");
        assert_eq!(v["fidelity"], "quick");
        assert_eq!(v["dt_s"], 2.0e-6);
        assert!((v["simulated_s"].as_f64().unwrap() - 0.7).abs() < 1e-12);
        assert_eq!(
            v["metrics"]["mass_vs_time_kg"],
            serde_json::json!([88.1, 86.0])
        );
        assert_eq!(
            v["files"],
            serde_json::json!(["mass_vs_time.csv", "mass_vs_time.png"])
        );
        let r = &v["references"][0];
        assert_eq!(r["metric"], "flow_rate_kg_per_s");
        let e = r["relative_error"].as_f64().unwrap();
        assert!((e - (29.7 - 28.6) / 28.6).abs() < 1e-15 && e > 0.0);
        let ref_keys: Vec<&String> = r.as_object().unwrap().keys().collect();
        assert_eq!(ref_keys.len(), 4);
    }

    #[test]
    fn metrics_keep_insertion_order_and_null() {
        let mut r = Report::new("impact", 3);
        r.metric("contact_duration_s", 1e-4)
            .metric("max_overlap_m", 1e-5)
            .metric_null("tangential_restitution")
            .metric_opt("restitution_normal", Some(0.9))
            .metric("contact_duration_s", 2e-4);
        let json = r.to_json();
        let a = json.find("contact_duration_s").unwrap();
        let b = json.find("max_overlap_m").unwrap();
        let c = json.find("tangential_restitution").unwrap();
        assert!(a < b && b < c);
        assert!(json.contains("\"tangential_restitution\": null"), "{json}");
        assert_eq!(r.metric_number("contact_duration_s"), Some(2e-4));
    }

    #[test]
    fn references_need_a_finite_number_metric() {
        let mut r = Report::new("impact", 3);
        r.metric_array("velocity_after_m_per_s", &[0.0, 0.0, 1.0])
            .metric_null("tangential_restitution");
        r.metric("restitution_normal", 0.45);
        assert!(r.add_reference("missing_s", 1.0, "x").is_err());
        assert!(r.add_reference("velocity_after_m_per_s", 1.0, "x").is_err());
        assert!(r.add_reference("tangential_restitution", 1.0, "x").is_err());
        assert!(r.add_reference("restitution_normal", 0.0, "x").is_err());
        r.add_reference("restitution_normal", 0.5, "input").unwrap();
        let e = r.relative_error("restitution_normal").unwrap();
        assert!(
            (e + 0.1).abs() < 1e-12,
            "signed: below the reference is negative, got {e}"
        );
    }

    #[test]
    fn non_finite_metric_is_refused_at_write() {
        let dir = test_dir::fresh("report-nan");
        let mut r = Report::new("impact", 3);
        r.metric("max_normal_force_n", f64::NAN);
        assert!(matches!(r.write(&dir), Err(ExperimentError::Metric { .. })));
        assert!(!dir.join(REPORT_FILE).exists());
    }

    #[test]
    fn write_creates_dir_and_round_trips() {
        let scratch = test_dir::fresh("report");
        let dir = scratch.join("silo_2d");
        let mut r = silo();
        r.parameter("model", "hertz")
            .parameter("spin_rad_per_s", vec![1.0, 2.0, 3.0]);
        r.parameter_serialized("fidelity", &Fidelity::Paper)
            .unwrap();
        let path = r.finish(&dir).unwrap();
        assert_eq!(path, dir.join("report.json"));
        let back = Report::read(&path).unwrap();
        assert!(back.wall_seconds > 0.0);
        assert_eq!(
            back.parameters.keys().collect::<Vec<_>>(),
            ["opening_m", "model", "spin_rad_per_s", "fidelity"]
        );
        let mut expected = r.clone();
        expected.wall_seconds = back.wall_seconds;
        assert_eq!(back, expected);
    }
}
