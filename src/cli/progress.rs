//! Progress of long commands: a bar with an ETA when stderr is a terminal,
//! the plain lines of a log otherwise (a pipe, a file, a Slurm job's
//! output), so nothing that reads those lines changes.

use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;

/// A progress display over positions 0..=`len`; clones draw the same bar.
#[derive(Clone)]
pub struct Progress {
    bar: Option<ProgressBar>,
}

impl Progress {
    /// A bar if stderr is a terminal; `unit` names the position in the
    /// bar's text (`mm`, `%`).
    pub fn new(len: u64, unit: &str) -> Self {
        Self::with(std::io::stderr().is_terminal(), len, unit)
    }

    /// A bar when `terminal`, whatever stderr is (drawn to stderr).
    pub fn with(terminal: bool, len: u64, unit: &str) -> Self {
        let bar = terminal.then(|| {
            let template = format!(
                "[{{elapsed_precise}}] {{bar:24.cyan/blue}} {{pos}}/{{len}} {unit}  ETA {{eta}}  {{msg}}"
            );
            let style = ProgressStyle::with_template(&template)
                .expect("a valid template")
                .progress_chars("=> ");
            let bar = ProgressBar::new(len).with_style(style);
            // Drawn even when indicatif cannot tell the terminal's size.
            bar.set_draw_target(indicatif::ProgressDrawTarget::stderr_with_hz(4));
            bar
        });
        Progress { bar }
    }

    /// Whether a bar is drawn (else [`Progress::line`] prints lines).
    pub fn is_bar(&self) -> bool {
        self.bar.is_some()
    }

    /// Moves the bar to `pos` with `message` beside it (no-op without one).
    pub fn set(&self, pos: u64, message: String) {
        if let Some(b) = &self.bar {
            b.set_message(message);
            b.set_position(pos);
        }
    }

    /// A line of the log: above the bar, or on stderr.
    pub fn line(&self, text: &str) {
        match &self.bar {
            Some(b) => b.println(text),
            None => eprintln!("{text}"),
        }
    }

    /// Removes the bar before the summary is printed.
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
