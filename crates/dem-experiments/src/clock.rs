//! The program's wall clock, so `wall_seconds` in `report.json` covers the whole run, set-up included.

use std::sync::OnceLock;
use std::time::Instant;

static START: OnceLock<Instant> = OnceLock::new();

/// Starts the program's wall clock, if it is not running yet; later calls do nothing.
///
/// [`crate::cli::parse_or_exit`] calls it first thing, so a program that parses its flags with it measures
/// from the start of `main`. Call it yourself before any other work otherwise.
pub fn start_clock() {
    START.get_or_init(Instant::now);
}

/// Seconds of wall time since [`start_clock`] (which this starts, returning 0, if nothing did before).
pub fn wall_seconds() -> f64 {
    START.get_or_init(Instant::now).elapsed().as_secs_f64()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clock_is_monotone() {
        start_clock();
        let a = wall_seconds();
        std::thread::sleep(std::time::Duration::from_millis(2));
        let b = wall_seconds();
        assert!(b > a && a >= 0.0);
    }
}
