//! crawlgait's physics check: a crawl cycle played on the robot in the rapier rigid-body engine
//! (f64), with position servos limited to the motors' effort, measured against what the plan
//! predicted.
//!
//! The only crate of the workspace that depends on the engine. [`RobotWorld`] builds the world
//! from the project's own [`crawlgait_core::model::RobotModel`]; [`servo`] drives its joints;
//! [`simulate`] plays a [`Motion`] and returns a [`SimReport`] (what `sim.json` holds).

pub mod convert;
pub mod error;
pub mod measure;
pub mod motion;
pub mod report;
pub mod servo;
pub mod settings;
pub mod settle;
pub mod simulate;
pub mod world;

pub use error::{Result, SimError};
pub use motion::Motion;
pub use report::{SimFile, SimReport};
pub use settings::{ServoSettings, SimSettings};
pub use simulate::{Conditions, simulate, simulate_with_progress};
pub use world::RobotWorld;
