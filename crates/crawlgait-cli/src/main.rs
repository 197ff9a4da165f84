//! `crawlgait`: design, optimize, check and export crawl gaits for humanoid robots.
//!
//! A thin layer over `crawlgait-core`: it parses flags, turns them into validated settings before
//! any work starts, calls the library, and prints. Every error ends the program with exit code 2
//! and a message that names the file, field and value.

mod args;
mod commands;
mod config;
mod elbow_distance_cache;
mod progress;
mod svg;

use std::process::ExitCode;

use clap::Parser;

/// A reader that closes our standard output early (`crawlgait table | head -1`) is not an
/// error: the printing macros panic on the broken pipe, and this ends the program quietly
/// instead, as the reader asked. Every other panic keeps the default report.
fn quiet_on_broken_pipe() {
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let payload = info.payload();
        let message = payload
            .downcast_ref::<String>()
            .map(String::as_str)
            .or_else(|| payload.downcast_ref::<&str>().copied())
            .unwrap_or("");
        if message.starts_with("failed printing to stdout") && message.contains("Broken pipe") {
            std::process::exit(0);
        }
        default_hook(info);
    }));
}

/// A job that ran to its end but whose result may not be used (no feasible gait, every export
/// refused): the program says why and exits with code 1, after everything was written and the
/// summary printed. Errors of input or of the work itself exit with 2.
#[derive(Debug)]
pub struct Unusable(pub String);

impl std::fmt::Display for Unusable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Unusable {}

fn main() -> ExitCode {
    quiet_on_broken_pipe();
    let cli = args::Cli::parse();
    match commands::dispatch(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("error: {error}");
            for cause in error.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            if error.downcast_ref::<Unusable>().is_some() {
                ExitCode::from(1)
            } else {
                ExitCode::from(2)
            }
        }
    }
}
