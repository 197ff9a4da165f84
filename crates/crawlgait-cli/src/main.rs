//! `crawlgait`: design, optimize, check and export crawl gaits for humanoid robots.
//!
//! A thin layer over `crawlgait-core`: it parses flags, turns them into validated settings before
//! any work starts, calls the library, and prints. Every error ends the program with exit code 2
//! and a message that names the file, field and value.

mod args;
mod commands;
mod config;
mod svg;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = args::Cli::parse();
    match commands::dispatch(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(error) => {
            eprintln!("error: {error}");
            for cause in error.chain().skip(1) {
                eprintln!("  caused by: {cause}");
            }
            ExitCode::from(2)
        }
    }
}
