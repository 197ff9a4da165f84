//! The rigid-body robot model: built once from a URDF (or the embedded Nao), never changed by
//! algorithms. Scratch space for algorithms lives in [`Workspace`].

mod inertia;
pub mod mesh;
mod mesh_path;
pub mod nao;
pub mod robot;
pub mod urdf;
mod urdf_sanitize;
pub mod workspace;

pub use nao::{load_robot, load_robot_with, nao};
pub use robot::{Body, Collision, Frame, Joint, JointKind, JointLimits, Mimic, RobotModel, Shape};
pub use workspace::Workspace;
