//! The flags every experiment program takes ([`CommonArgs`]), flag parsing that keeps the contract's exit
//! statuses ([`parse_or_exit`]), and the rayon pool set-up for `--threads` ([`init_thread_pool`]).

use crate::error::{ExperimentError, Result};
use crate::fidelity::Fidelity;
use crate::validate::{parse_count, parse_positive};
use clap::builder::{PossibleValuesParser, TypedValueParser};
use clap::{Args, Parser};
use std::ffi::OsString;
use std::path::{Path, PathBuf};

/// The flags of `CONTRACT.md` that every program takes, as they appear in `--help`.
pub const CONTRACT_FLAGS: [&str; 8] = [
    "--fidelity",
    "--out",
    "--threads",
    "--seed",
    "--dim",
    "--quiet",
    "--checkpoint-every",
    "--resume",
];

/// The flags of `CONTRACT.md` that every program takes. Flatten it into the program's own parser:
///
/// ```
/// use clap::Parser;
/// use dem_experiments::prelude::*;
///
/// /// One collision of a particle with a wall.
/// #[derive(Parser)]
/// struct Cli {
///     #[command(flatten)]
///     common: CommonArgs,
///     /// Particle radius, m.
///     #[arg(long, default_value_t = 0.01, value_parser = parse_positive)]
///     radius: f64,
/// }
///
/// let cli = Cli::try_parse_from(["impact", "--fidelity", "quick", "--radius", "0.02"]).unwrap();
/// assert_eq!(cli.common.fidelity, Fidelity::Quick);
/// assert_eq!(cli.common.seed, 1);
/// assert_eq!(cli.common.out_dir("impact"), std::path::Path::new("target/experiments/impact"));
/// ```
#[derive(Debug, Clone, PartialEq, Args)]
pub struct CommonArgs {
    /// Run size: quick (<= 60 s on 2 cores), standard (<= 15 min), paper (the paper's full size).
    #[arg(long, value_enum, default_value_t = Fidelity::Standard)]
    pub fidelity: Fidelity,
    /// Directory for every output file [default: target/experiments/NAME].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// Worker threads [default: all cores].
    #[arg(long, value_name = "N", value_parser = parse_count)]
    pub threads: Option<usize>,
    /// Seed of every random choice.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub seed: u64,
    /// Dimension, where the program has both [default: the paper's choice].
    #[arg(
        long,
        value_name = "2|3",
        value_parser = PossibleValuesParser::new(["2", "3"]).map(|s| s.parse::<u8>().expect("2 or 3"))
    )]
    pub dim: Option<u8>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Save a checkpoint every S seconds of simulated time, into DIR.
    #[arg(long, value_name = "S", value_parser = parse_positive)]
    pub checkpoint_every: Option<f64>,
    /// Continue from a checkpoint file; the result is bit-identical to the uninterrupted run.
    #[arg(long, value_name = "FILE", value_parser = parse_existing_file)]
    pub resume: Option<PathBuf>,
}

impl Default for CommonArgs {
    /// The values with no flag given: standard fidelity, seed 1, all cores, the program's own out dir and dim.
    fn default() -> Self {
        Self {
            fidelity: Fidelity::Standard,
            out: None,
            threads: None,
            seed: 1,
            dim: None,
            quiet: false,
            checkpoint_every: None,
            resume: None,
        }
    }
}

impl CommonArgs {
    /// The output directory: `--out`, or `target/experiments/NAME` relative to the working directory.
    pub fn out_dir(&self, name: &str) -> PathBuf {
        self.out
            .clone()
            .unwrap_or_else(|| Path::new("target").join("experiments").join(name))
    }

    /// The worker thread count: `--threads`, or every core the operating system offers (1 if it cannot say).
    pub fn threads(&self) -> usize {
        self.threads.unwrap_or_else(available_cores)
    }

    /// `--dim`, or `default` (the paper's choice) when not given.
    pub fn dim_or(&self, default: u8) -> u8 {
        self.dim.unwrap_or(default)
    }

    /// `--dim` or `default`, refused with exit status 2 if the program does not have it: a 3D-only program
    /// calls `dim_among(3, &[3])`, so `--dim 2` names the flag and the value.
    pub fn dim_among(&self, default: u8, allowed: &[u8]) -> Result<u8> {
        let dim = self.dim_or(default);
        if allowed.contains(&dim) {
            Ok(dim)
        } else {
            let list: Vec<String> = allowed.iter().map(u8::to_string).collect();
            Err(ExperimentError::bad_flag(
                "--dim",
                dim,
                format!("this program runs only in dimension {}", list.join(" or ")),
            ))
        }
    }
}

impl CommonArgs {
    /// For a program without a time loop to checkpoint: `--checkpoint-every` or `--resume`, if given, is
    /// refused with exit status 2, naming the flag, its value and `why`.
    pub fn refuse_checkpoints(&self, why: &str) -> Result<()> {
        if let Some(s) = self.checkpoint_every {
            return Err(ExperimentError::bad_flag("--checkpoint-every", s, why));
        }
        if let Some(p) = &self.resume {
            return Err(ExperimentError::bad_flag("--resume", p.display(), why));
        }
        Ok(())
    }
}

/// Every core the operating system offers this process, 1 if it cannot say.
pub fn available_cores() -> usize {
    std::thread::available_parallelism().map_or(1, usize::from)
}

/// clap value parser: a path to an existing regular file (for `--resume`).
pub fn parse_existing_file(s: &str) -> std::result::Result<PathBuf, String> {
    let p = PathBuf::from(s);
    if p.is_file() {
        Ok(p)
    } else if p.exists() {
        Err("not a regular file".into())
    } else {
        Err("no such file".into())
    }
}

/// Parses the command line into `P`, keeping the contract's exit statuses; starts the wall clock first.
///
/// `--help` and `--version` print to stdout and exit 0. Any usage error (unknown flag, missing value,
/// unparsable number, a value refused by a value parser such as [`parse_positive`]) prints clap's message,
/// which names the flag and the value (`invalid value '-1' for '--radius <RADIUS>': must be > 0`), and exits 2.
/// Parsing is [`try_parse_from`]'s: negative numbers are values, not flags.
pub fn parse_or_exit<P: Parser>() -> P {
    crate::clock::start_clock();
    match try_parse_from(std::env::args_os()) {
        Ok(p) => p,
        Err(e) => {
            let code = clap_exit_code(&e);
            // Printing can only fail if the stream is closed; the exit status still says what happened.
            let _ = e.print();
            std::process::exit(code)
        }
    }
}

/// Parses `args` (the program name first) into `P` as [`parse_or_exit`] does, returning clap's error.
///
/// Every flag of `P` takes a negative number as its value (`--tangential-speed -1`, `--radius -0.1`, which
/// a value parser then refuses by name), where clap by default would read `-1` as an unknown flag. Numbers in
/// exponent form (`--dt -1e-6`) and comma-separated lists starting with a minus sign (`--spin -1,2,3`), which
/// clap's own negative-number rule does not cover, are joined to their flag (`--dt=-1e-6`) before parsing.
pub fn try_parse_from<P, I, T>(args: I) -> std::result::Result<P, clap::Error>
where
    P: Parser,
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let mut cmd = P::command().allow_negative_numbers(true);
    let matches = cmd.try_get_matches_from_mut(join_negative_values(args))?;
    P::from_arg_matches(&matches).map_err(|e| e.format(&mut cmd))
}

/// `--flag -1e-6` -> `--flag=-1e-6` where the value is a negative number or a list of numbers whose text
/// starts with `-`, so clap does not read it as a cluster of short flags (which would report `-1`, naming
/// neither the flag nor the value).
fn join_negative_values<I, T>(args: I) -> Vec<OsString>
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let numeric =
        |s: &str| s.starts_with('-') && s.split(',').all(|part| part.trim().parse::<f64>().is_ok());
    let mut out: Vec<OsString> = Vec::new();
    for arg in args.into_iter().map(Into::into) {
        let joined = match (out.last().and_then(|f| f.to_str()), arg.to_str()) {
            (Some(flag), Some(value))
                if flag.starts_with("--")
                    && flag.len() > 2
                    && !flag.contains('=')
                    && numeric(value) =>
            {
                Some(OsString::from(format!("{flag}={value}")))
            }
            _ => None,
        };
        match joined {
            Some(j) => *out.last_mut().expect("a flag precedes") = j,
            None => out.push(arg),
        }
    }
    out
}

/// The exit status for a clap error: 0 for `--help` and `--version` (which clap reports as errors), 2 for any
/// usage error.
pub fn clap_exit_code(e: &clap::Error) -> i32 {
    if e.use_stderr() {
        2
    } else {
        0
    }
}

/// Sets up rayon's global pool with `threads` workers.
///
/// Calling it again with the same count is harmless; a second call with another count, or a global pool that
/// someone else already built with another count, is [`ExperimentError::ThreadPool`].
pub fn init_thread_pool(threads: usize) -> Result<()> {
    let threads = threads.max(1);
    match rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("dem-worker-{i}"))
        .build_global()
    {
        Ok(()) => Ok(()),
        Err(_) if rayon::current_num_threads() == threads => Ok(()),
        Err(e) => Err(ExperimentError::ThreadPool(format!(
            "wanted {threads} threads but the global pool already has {}: {e}",
            rayon::current_num_threads()
        ))),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::error::ErrorKind;

    #[derive(Parser, Debug)]
    #[command(name = "impact", version)]
    struct Cli {
        #[command(flatten)]
        common: CommonArgs,
        #[arg(long, default_value_t = 0.01, value_parser = parse_positive)]
        radius: f64,
        #[arg(long, default_value_t = 0.0)]
        tangential_speed: f64,
        #[arg(long, default_value = "0", allow_hyphen_values = true)]
        spin: String,
    }

    fn parse(args: &[&str]) -> std::result::Result<Cli, clap::Error> {
        try_parse_from(std::iter::once("impact").chain(args.iter().copied()))
    }

    #[test]
    fn negative_numbers_are_values() {
        let cli = parse(&["--tangential-speed", "-1.5", "--spin", "-1,2,-3"]).unwrap();
        assert_eq!(cli.tangential_speed, -1.5);
        assert_eq!(
            crate::validate::spin_vector("--spin", &cli.spin, 3).unwrap(),
            [-1.0, 2.0, -3.0]
        );
    }

    /// Regression: `--dt -1e-6` was read as the short-flag cluster `-1e-6` and refused as "unexpected
    /// argument '-1'", naming neither flag nor value (and a valid `--tangential-speed -1e-3` was refused).
    #[test]
    fn negative_exponent_values_stay_with_their_flag() {
        let cli = parse(&["--tangential-speed", "-1e-3", "--spin", "-1e-2,2,3"]).unwrap();
        assert_eq!(cli.tangential_speed, -1e-3);
        assert_eq!(cli.spin, "-1e-2,2,3");
        let e = parse(&["--radius", "-1e-6"]).unwrap_err().to_string();
        assert!(e.contains("'-1e-6' for '--radius"), "{e}");
        // a flag's own `=` form and a value that is no number are left alone
        assert_eq!(
            parse(&["--tangential-speed=-2e0"])
                .unwrap()
                .tangential_speed,
            -2.0
        );
        assert!(parse(&["--radius", "-x"]).is_err());
    }

    #[test]
    fn defaults_follow_the_contract() {
        let cli = parse(&[]).unwrap();
        assert_eq!(cli.common, CommonArgs::default());
        assert_eq!(cli.common.fidelity, Fidelity::Standard);
        assert_eq!(cli.common.seed, 1);
        assert_eq!(cli.common.threads(), available_cores());
        assert_eq!(cli.common.dim_or(3), 3);
        assert_eq!(
            cli.common.out_dir("impact"),
            PathBuf::from("target/experiments/impact")
        );
        assert!(!cli.common.quiet);
        assert!(cli.common.checkpoint_every.is_none() && cli.common.resume.is_none());
    }

    #[test]
    fn every_common_flag_parses() {
        let file = std::env::temp_dir().join(format!("dem-exp-resume-{}.ckpt", std::process::id()));
        std::fs::write(&file, b"x").unwrap();
        let f = file.to_str().unwrap();
        let cli = parse(&[
            "--fidelity",
            "paper",
            "--out",
            "/tmp/x",
            "--threads",
            "2",
            "--seed",
            "7",
            "--dim",
            "2",
            "--quiet",
            "--checkpoint-every",
            "0.5",
            "--resume",
            f,
        ])
        .unwrap();
        std::fs::remove_file(&file).unwrap();
        let c = cli.common;
        assert_eq!(c.fidelity, Fidelity::Paper);
        assert_eq!(c.out_dir("impact"), PathBuf::from("/tmp/x"));
        assert_eq!(c.threads(), 2);
        assert_eq!(c.seed, 7);
        assert_eq!(c.dim, Some(2));
        assert!(c.quiet);
        assert_eq!(c.checkpoint_every, Some(0.5));
        assert_eq!(c.resume.as_deref(), Some(file.as_path()));
    }

    #[test]
    fn bad_values_exit_2_naming_flag_and_value() {
        for (args, flag, value) in [
            (&["--fidelity", "huge"][..], "--fidelity", "huge"),
            (&["--threads", "0"][..], "--threads", "0"),
            (&["--seed", "-3"][..], "--seed", "-3"),
            (&["--dim", "4"][..], "--dim", "4"),
            (
                &["--checkpoint-every", "-1"][..],
                "--checkpoint-every",
                "-1",
            ),
            (
                &["--resume", "/no/such/file.ckpt"][..],
                "--resume",
                "/no/such/file.ckpt",
            ),
            (&["--radius", "-0.1"][..], "--radius", "-0.1"),
            (&["--radius", "abc"][..], "--radius", "abc"),
        ] {
            let e = parse(args).unwrap_err();
            assert_eq!(clap_exit_code(&e), 2, "{args:?}");
            let msg = e.to_string();
            assert!(msg.contains(flag) && msg.contains(value), "{args:?}: {msg}");
        }
        let e = parse(&["--no-such-flag"]).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::UnknownArgument);
        assert_eq!(clap_exit_code(&e), 2);
        assert!(e.to_string().contains("--no-such-flag"));
    }

    #[test]
    fn help_and_version_exit_0() {
        let e = parse(&["--help"]).unwrap_err();
        assert_eq!(e.kind(), ErrorKind::DisplayHelp);
        assert_eq!(clap_exit_code(&e), 0);
        let help = e.to_string();
        for flag in CONTRACT_FLAGS {
            assert!(help.contains(flag), "{flag} missing from help:\n{help}");
        }
        let e = parse(&["--version"]).unwrap_err();
        assert_eq!(clap_exit_code(&e), 0);
    }

    #[test]
    fn dim_among_refuses_a_missing_dimension() {
        let c = CommonArgs {
            dim: Some(2),
            ..CommonArgs::default()
        };
        let e = c.dim_among(3, &[3]).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("--dim") && e.to_string().contains('2'));
        assert_eq!(CommonArgs::default().dim_among(3, &[3]).unwrap(), 3);
    }

    #[test]
    fn programs_without_a_time_loop_refuse_checkpoint_flags() {
        let why = "this program has no time loop to checkpoint";
        assert!(CommonArgs::default().refuse_checkpoints(why).is_ok());
        let c = CommonArgs {
            checkpoint_every: Some(0.5),
            ..CommonArgs::default()
        };
        let e = c.refuse_checkpoints(why).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert_eq!(
            e.to_string(),
            "invalid value '0.5' for '--checkpoint-every': this program has no time loop to checkpoint"
        );
        let c = CommonArgs {
            resume: Some(PathBuf::from("/tmp/x.ckpt")),
            ..CommonArgs::default()
        };
        let e = c.refuse_checkpoints(why).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("'--resume'"), "{e}");
    }

    #[test]
    fn thread_pool_accepts_the_same_count_twice() {
        init_thread_pool(2).unwrap();
        init_thread_pool(2).unwrap();
        assert_eq!(rayon::current_num_threads(), 2);
        assert!(init_thread_pool(3).is_err());
    }
}
