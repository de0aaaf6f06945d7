//! The throughput table written by `benches/peer_comparison.sh` (`--csv`; `benches/peer_repeats.sh`
//! writes the same table beside its repeats) and its plot of particle-steps per second against the
//! particle count, one line per code and thread count (the `bench_plot` program).
//!
//! The table is CSV with the header [`THROUGHPUT_HEADER`]:
//! `code,n,threads,particle_steps_per_s,contacts_per_particle`, one row per run; `code` is a name
//! without commas (`dem`, `lammps`, `liggghts`), `n` the particle count, `threads` the threads
//! or MPI ranks, `particle_steps_per_s` particles x timed steps / timed wall seconds.

use crate::output::LinePlot;
use std::collections::BTreeMap;

/// The header line of the throughput table.
pub const THROUGHPUT_HEADER: &str = "code,n,threads,particle_steps_per_s,contacts_per_particle";

/// One run of the throughput table.
#[derive(Clone, Debug, PartialEq)]
pub struct ThroughputRow {
    /// The code timed (`dem`, `lammps`, `liggghts`).
    pub code: String,
    /// Particles.
    pub n: usize,
    /// Threads (ours) or MPI ranks (the peers).
    pub threads: usize,
    /// Particles x timed steps / timed wall seconds, 1/s.
    pub particle_steps_per_s: f64,
    /// Contacts per particle at the end (2 x touching pairs / N).
    pub contacts_per_particle: f64,
}

/// A malformed throughput table.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum TableError {
    /// The first line (after `#` comments) is not [`THROUGHPUT_HEADER`].
    #[error("the first line that is not a comment must be the header `{THROUGHPUT_HEADER}`, found {found:?}")]
    Header {
        /// The first line as found.
        found: String,
    },
    /// A row without five comma-separated fields.
    #[error("line {line}: expected 5 comma-separated fields, found {fields} in {text:?}")]
    Fields {
        /// 1-based line number.
        line: usize,
        /// Fields found.
        fields: usize,
        /// The row.
        text: String,
    },
    /// A field that does not parse or is out of range.
    #[error("line {line}: field `{field}` = {value:?}: {expected}")]
    Value {
        /// 1-based line number.
        line: usize,
        /// The column's name.
        field: &'static str,
        /// The text found.
        value: String,
        /// What it must be.
        expected: &'static str,
    },
    /// No rows after the header.
    #[error("the table has a header but no rows")]
    Empty,
}

/// Parses the throughput table (see the module docs). Blank lines and lines starting with `#`
/// (comments: where the numbers come from) are skipped.
pub fn parse_throughput(text: &str) -> Result<Vec<ThroughputRow>, TableError> {
    let mut lines = text.lines().enumerate().filter(|(_, l)| {
        let t = l.trim();
        !t.is_empty() && !t.starts_with('#')
    });
    match lines.next() {
        Some((_, h)) if h.trim() == THROUGHPUT_HEADER => {}
        other => {
            return Err(TableError::Header {
                found: other.map(|(_, l)| l.to_string()).unwrap_or_default(),
            })
        }
    }
    let mut rows = Vec::new();
    for (k, l) in lines {
        let line = k + 1;
        let f: Vec<&str> = l.split(',').map(str::trim).collect();
        if f.len() != 5 {
            return Err(TableError::Fields {
                line,
                fields: f.len(),
                text: l.to_string(),
            });
        }
        let bad = |field, value: &str, expected| TableError::Value {
            line,
            field,
            value: value.to_string(),
            expected,
        };
        if f[0].is_empty() {
            return Err(bad("code", f[0], "a non-empty name"));
        }
        let count = |field, s: &str| {
            s.parse::<usize>()
                .ok()
                .filter(|&v| v > 0)
                .ok_or_else(|| bad(field, s, "a positive whole number"))
        };
        let n = count("n", f[1])?;
        let threads = count("threads", f[2])?;
        let particle_steps_per_s = f[3]
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite() && *v > 0.0)
            .ok_or_else(|| bad("particle_steps_per_s", f[3], "a positive finite number"))?;
        let contacts_per_particle = f[4]
            .parse::<f64>()
            .ok()
            .filter(|v| v.is_finite() && *v >= 0.0)
            .ok_or_else(|| {
                bad(
                    "contacts_per_particle",
                    f[4],
                    "a non-negative finite number",
                )
            })?;
        rows.push(ThroughputRow {
            code: f[0].to_string(),
            n,
            threads,
            particle_steps_per_s,
            contacts_per_particle,
        });
    }
    if rows.is_empty() {
        return Err(TableError::Empty);
    }
    Ok(rows)
}

/// The plot of the table: x = log10 of the particle count, y = million particle-steps per
/// second from 0, one line per (code, threads), its points in increasing N (the median where a size
/// was run more than once: on a shared VM a repeat now and then loses a core or its cache to another
/// tenant, and the median ignores such a repeat where the mean would not; an even count takes the
/// mean of the middle two).
pub fn throughput_plot(rows: &[ThroughputRow], title: &str) -> LinePlot {
    let mut lines: BTreeMap<(String, usize), BTreeMap<usize, Vec<f64>>> = BTreeMap::new();
    for r in rows {
        lines
            .entry((r.code.clone(), r.threads))
            .or_default()
            .entry(r.n)
            .or_default()
            .push(r.particle_steps_per_s);
    }
    let mut plot = LinePlot::new(
        title,
        "log10 N (particles)",
        "million particle-steps per second",
    )
    .size(900, 600);
    // from zero, so the lines' ratios read true; headroom for the legend
    let top = rows
        .iter()
        .map(|r| r.particle_steps_per_s / 1e6)
        .fold(0.0, f64::max);
    plot = plot.y_range(0.0, 1.3 * top);
    for ((code, t), pts) in lines {
        let unit = match (code.as_str(), t) {
            ("dem", 1) => "thread",
            ("dem", _) => "threads",
            (_, 1) => "rank",
            _ => "ranks",
        };
        plot = plot.series(
            format!("{code} {t} {unit}"),
            pts.into_iter()
                .map(|(n, runs)| ((n as f64).log10(), median(runs) / 1e6)),
        );
    }
    plot
}

/// The median of `v` (not empty; the values are finite, as the parser checks).
fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let k = v.len() / 2;
    if v.len() % 2 == 1 {
        v[k]
    } else {
        0.5 * (v[k - 1] + v[k])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TABLE: &str = "# made up
code,n,threads,particle_steps_per_s,contacts_per_particle
dem,5000,1,8.8e6,4.18
lammps,5000,1,6.7e6,4.21
dem,20000,1,7.3e6,4.34
dem,20000,1,7.5e6,4.34
dem,20000,1,2.0e6,4.34
lammps,20000,1,6.5e6,4.37
dem,5000,2,9.1e6,4.18
";

    /// A made-up table: the rows parse, the plot has one line per code and thread count with the
    /// median of a repeated size (7.3 of 7.3, 7.5 and 2.0, where the mean would be 5.6), and the PNG
    /// is written (a PNG signature at the start).
    #[test]
    fn plot_of_a_small_table_is_written() {
        let rows = parse_throughput(TABLE).unwrap();
        assert_eq!(rows.len(), 7);
        assert_eq!(rows[2].n, 20000);
        let plot = throughput_plot(&rows, "test");
        let labels: Vec<&str> = plot.series.iter().map(|s| s.label.as_str()).collect();
        assert_eq!(labels, ["dem 1 thread", "dem 2 threads", "lammps 1 rank"]);
        let dem1 = &plot.series[0].points;
        assert_eq!(dem1.len(), 2);
        assert!((dem1[1].0 - 20000f64.log10()).abs() < 1e-12);
        assert!((dem1[1].1 - 7.3).abs() < 1e-12);
        assert!((dem1[0].1 - 8.8).abs() < 1e-12);
        assert_eq!(median(vec![4.0, 1.0, 3.0, 2.0]), 2.5);
        assert_eq!(plot.y_range, Some((0.0, 1.3 * 9.1)));
        let dir = crate::output::test_dir::fresh("bench_plot");
        let path = plot.write_png(dir.join("throughput.png")).unwrap();
        let bytes = std::fs::read(path).unwrap();
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    }

    #[test]
    fn malformed_tables_are_refused_naming_the_line() {
        let no_header = "dem,5000,1,8.8e6,4.18\n";
        assert!(matches!(
            parse_throughput(no_header),
            Err(TableError::Header { .. })
        ));
        let short = format!("{THROUGHPUT_HEADER}\ndem,5000,1,8.8e6\n");
        assert_eq!(
            parse_throughput(&short),
            Err(TableError::Fields {
                line: 2,
                fields: 4,
                text: "dem,5000,1,8.8e6".into()
            })
        );
        let bad_n = format!("{THROUGHPUT_HEADER}\ndem,5000,1,8.8e6,4.1\ndem,-5,1,8.8e6,4.1\n");
        let e = parse_throughput(&bad_n).unwrap_err();
        assert!(
            matches!(
                e,
                TableError::Value {
                    line: 3,
                    field: "n",
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().contains("line 3") && e.to_string().contains("\"-5\""));
        let nan = format!("{THROUGHPUT_HEADER}\ndem,5000,1,NaN,4.1\n");
        assert!(matches!(
            parse_throughput(&nan),
            Err(TableError::Value {
                field: "particle_steps_per_s",
                ..
            })
        ));
        assert_eq!(
            parse_throughput(&format!("{THROUGHPUT_HEADER}\n")),
            Err(TableError::Empty)
        );
    }
}
