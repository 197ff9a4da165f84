//! The report of a `crawlgait run`: one self-contained HTML file a person opens in any browser,
//! with no network. Inline SVG plots drawn by plotters' SVG backend (no font rendering: the
//! browser draws the text), the crawl animation drawn by a little JavaScript of our own from
//! the outlines of the robot's collision shapes, and a summary.
//!
//! The caller (the CLI's `report` command) reads the run folder and rebuilds what the files do
//! not hold (the body placements of the cycle's frames, the best nominal gait); this crate
//! parses the JSON files it is given ([`input`]), computes the per-frame series it plots
//! ([`series`], [`animation`]) and writes the page ([`page::render`]).

pub mod animation;
pub mod error;
pub mod input;
pub mod page;
pub mod plots;
pub mod sections;
pub mod series;

pub use error::{Error, Result};
pub use input::{ChecksFile, GaitFile, ReportInput, SimFile};
pub use page::render;
