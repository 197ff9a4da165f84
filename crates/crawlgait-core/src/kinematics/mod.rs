//! Kinematics: 3-D forward kinematics, Jacobians and centre of mass on the robot model; the planar
//! chains of the projected profile; the arm mapping; the full-body crawl pose.

pub mod arm;
pub mod arm_solver;
pub mod center_of_mass;
pub mod closed_chain;
pub mod crawl_model;
pub mod crawl_pose;
pub mod feasibility;
pub mod forward;
pub mod inverse_dynamics;
pub mod jacobian;
pub mod open_chain;
pub mod profile;
pub mod profile_draft;
