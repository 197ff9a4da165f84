//! Gaits: spline parameterisations of the closed-chain phase, its cost, and the whole cycle.

pub mod checks;
pub mod cost;
pub mod cycle;
pub mod design;
pub mod elbow_search;
pub mod frames;
pub mod servo_targets;
pub mod spline;
pub mod stroke_torque;
