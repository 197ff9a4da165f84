//! Sampled full-body motion: the data the whole crawl cycle produces and its checks read.

use nalgebra::IsometryMatrix3;
use serde::{Deserialize, Serialize};

/// Which part of the crawl cycle (seed Fig. 14) a frame belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PhaseKind {
    /// Resting on the trunk, moving the forearms or the toes (open chain, seed 4.1-4.7; the
    /// seed rests on chest and knees, see [`crate::gait::cycle`]).
    OpenChain,
    /// Toes and forearms on the floor, the body carried forward (closed chain, 4.8-4.20).
    ClosedChain,
    /// Between the two: raising the body onto toes and forearms, or setting it down.
    Transition,
}

/// A floor contact active in a frame: a frame of the model and how far below its origin the
/// contact lies (the forearm radius for forearm axis frames, the sphere's radius for a sphere's
/// centre, 0 for toes and the trunk's edge).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ActiveContact {
    /// Frame index in the robot model.
    pub frame: usize,
    /// Distance (m) below the frame origin, along -z world, of the contact point.
    pub radius_m: f64,
}

/// One sampled instant of the whole-body motion.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionFrame {
    /// Time (s) from the start of the motion.
    pub time_s: f64,
    /// Every joint of the model (rad), model order, mimic joints enforced.
    pub q: Vec<f64>,
    /// The root body's placement in the world (floor z = 0, x forward).
    pub base: IsometryMatrix3<f64>,
    /// The phase.
    pub phase: PhaseKind,
    /// The name of the segment (e.g. "right_arm_forward", "left_arm_forward", "legs_forward",
    /// "raise", "stroke", "set_down").
    pub segment: String,
    /// The contacts that carry the robot in this frame.
    pub contacts: Vec<ActiveContact>,
}
