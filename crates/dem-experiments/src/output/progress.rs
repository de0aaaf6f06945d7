//! [`Progress`]: a progress bar with the remaining time, on `indicatif`.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressFinish, ProgressStyle};
use std::io::IsTerminal;
use std::time::Duration;

/// A progress bar over a known number of steps, drawn on stderr with the elapsed and remaining time.
///
/// Hidden (every call is then a cheap no-op) with `--quiet` or when stderr is not a terminal, so logs and CI
/// output stay clean. It draws on stderr, never stdout, because the last line on stdout belongs to
/// `report: DIR/report.json`. Redraws are limited to about 10 per second by indicatif, so calling
/// [`Progress::set_position`] every step costs one atomic store.
#[derive(Debug, Clone)]
pub struct Progress {
    bar: ProgressBar,
}

impl Progress {
    /// A bar over `total` steps, labelled `message`; hidden if `quiet` or stderr is not a terminal.
    pub fn new(total: u64, message: &str, quiet: bool) -> Self {
        let visible = !quiet && std::io::stderr().is_terminal();
        Self::with_visibility(total, message, visible)
    }

    /// A bar that draws nothing, for tests and library callers.
    pub fn hidden(total: u64) -> Self {
        Self::with_visibility(total, "", false)
    }

    fn with_visibility(total: u64, message: &str, visible: bool) -> Self {
        let target = if visible {
            ProgressDrawTarget::stderr_with_hz(10)
        } else {
            ProgressDrawTarget::hidden()
        };
        Self::with_target(total, message, target, visible)
    }

    /// A bar drawn on `target` (ticking twice a second by itself if `tick`).
    fn with_target(total: u64, message: &str, target: ProgressDrawTarget, tick: bool) -> Self {
        // A bar dropped by an early return (an error) clears itself rather than leaving a stale line.
        let bar = ProgressBar::with_draw_target(Some(total), target)
            .with_finish(ProgressFinish::AndClear);
        let style = ProgressStyle::with_template(
            "{msg} [{bar:30}] {percent:>3}% {human_pos}/{human_len} | {elapsed} elapsed, {eta} left",
        )
        .expect("the template is valid")
        .progress_chars("=> ");
        bar.set_style(style);
        bar.set_message(message.to_string());
        if tick {
            bar.enable_steady_tick(Duration::from_millis(500));
        }
        Self { bar }
    }

    /// Whether the bar is drawn.
    pub fn is_visible(&self) -> bool {
        !self.bar.is_hidden()
    }

    /// Sets the number of steps done.
    pub fn set_position(&self, done: u64) {
        self.bar.set_position(done);
    }

    /// Adds `n` steps done.
    pub fn inc(&self, n: u64) {
        self.bar.inc(n);
    }

    /// Steps done so far.
    pub fn position(&self) -> u64 {
        self.bar.position()
    }

    /// Changes the label, e.g. from `filling` to `discharging`.
    pub fn set_message(&self, message: &str) {
        self.bar.set_message(message.to_string());
    }

    /// Changes the total, e.g. when a phase ends by a condition rather than a step count.
    pub fn set_total(&self, total: u64) {
        self.bar.set_length(total);
    }

    /// Prints a line above the bar (on stderr) without tearing it.
    pub fn println(&self, line: &str) {
        if self.is_visible() {
            self.bar.println(line);
        } else {
            eprintln!("{line}");
        }
    }

    /// Removes the bar from the terminal.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A terminal that keeps what is drawn on it.
    #[derive(Debug, Clone, Default)]
    struct Screen(std::sync::Arc<std::sync::Mutex<String>>);

    impl indicatif::TermLike for Screen {
        fn width(&self) -> u16 {
            120
        }
        fn move_cursor_up(&self, _: usize) -> std::io::Result<()> {
            Ok(())
        }
        fn move_cursor_down(&self, _: usize) -> std::io::Result<()> {
            Ok(())
        }
        fn move_cursor_right(&self, _: usize) -> std::io::Result<()> {
            Ok(())
        }
        fn move_cursor_left(&self, _: usize) -> std::io::Result<()> {
            Ok(())
        }
        fn write_line(&self, s: &str) -> std::io::Result<()> {
            self.write_str(&format!("{s}\n"))
        }
        fn write_str(&self, s: &str) -> std::io::Result<()> {
            self.0.lock().unwrap().push_str(s);
            Ok(())
        }
        fn clear_line(&self) -> std::io::Result<()> {
            Ok(())
        }
        fn flush(&self) -> std::io::Result<()> {
            Ok(())
        }
    }

    /// A visible bar, drawn on a terminal that keeps its text: half way through 200 steps done in about
    /// 1 s it shows the message, the fraction and the count done, the elapsed time and the remaining time
    /// (`Ns left`, indicatif's estimate from the rate so far: about 1 s here, so 0 to 3 s).
    #[test]
    fn visible_bar_shows_the_count_and_the_remaining_time() {
        let screen = Screen::default();
        let p = Progress::with_target(
            200,
            "discharge",
            ProgressDrawTarget::term_like(Box::new(screen.clone())),
            false,
        );
        assert!(p.is_visible());
        for k in 1..=100 {
            std::thread::sleep(Duration::from_millis(10));
            p.set_position(k);
        }
        p.bar.tick();
        let text = screen.0.lock().unwrap().clone();
        let last = text.rsplit("discharge [").next().unwrap_or("").trim_end();
        assert!(last.contains(" 50% 100/200 | "), "{last:?}");
        let (elapsed, left) = last
            .split_once(" | ")
            .and_then(|(_, t)| t.split_once(" elapsed, "))
            .unwrap_or_else(|| panic!("{last:?}"));
        let secs = |d: &str| {
            d.strip_suffix('s')
                .and_then(|n| n.parse::<u32>().ok())
                .unwrap_or_else(|| panic!("{d:?} in {last:?}"))
        };
        assert!(secs(elapsed) <= 3, "{last:?}");
        let left = secs(
            left.strip_suffix(" left")
                .unwrap_or_else(|| panic!("{last:?}")),
        );
        assert!(left <= 3, "{last:?}");
    }

    #[test]
    fn hidden_bar_counts() {
        let p = Progress::new(100, "test", true);
        assert!(!p.is_visible());
        p.set_position(10);
        p.inc(5);
        assert_eq!(p.position(), 15);
        p.set_total(200);
        p.finish();
        assert!(!Progress::hidden(3).is_visible());
    }
}
