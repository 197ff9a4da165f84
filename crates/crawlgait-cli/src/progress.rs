//! Progress bars for the long commands (table, optimize, run, report, simulate): drawn on
//! standard error only when it is a terminal and `--quiet` was not given, so that piped or
//! redirected output stays clean.

use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};

use indicatif::{ProgressBar, ProgressStyle};

static QUIET: AtomicBool = AtomicBool::new(false);

/// `--quiet`: no progress bars for the rest of the process.
pub fn set_quiet(quiet: bool) {
    QUIET.store(quiet, Ordering::Relaxed);
}

/// Whether bars are drawn: standard error is a terminal and nobody asked for quiet.
pub fn enabled() -> bool {
    !QUIET.load(Ordering::Relaxed) && std::io::stderr().is_terminal()
}

fn styled(bar: ProgressBar, template: &str) -> ProgressBar {
    bar.set_style(
        ProgressStyle::with_template(template).unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar
}

/// A bar over `len` steps (hidden when not [`enabled`] or when the caller is `quiet`, e.g.
/// printing JSON). `template` is indicatif's (`{bar:40} {pos}/{len} {elapsed}`).
pub fn bar(len: u64, template: &str, quiet: bool) -> ProgressBar {
    if quiet || !enabled() {
        return ProgressBar::hidden();
    }
    styled(ProgressBar::new(len), template)
}

/// A spinner with a message, for work of unknown length; ticks on its own.
pub fn spinner(message: &str, quiet: bool) -> ProgressBar {
    if quiet || !enabled() {
        return ProgressBar::hidden();
    }
    let bar = styled(ProgressBar::new_spinner(), "{spinner} {msg} {elapsed}");
    bar.set_message(message.to_string());
    bar.enable_steady_tick(std::time::Duration::from_millis(120));
    bar
}
