//! The physics crate's one error type.

/// What can go wrong building, driving or reading a simulation. Infeasible gaits, falls and
/// saturated motors are *results* (in [`crate::SimReport`]), not errors: an error means the
/// input was wrong or the engine's state stopped being a number.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// The core library refused something (a file, a model, a pose).
    #[error(transparent)]
    Core(#[from] crawlgait_core::Error),
    /// A motion file is not playable on this robot.
    #[error("{source_name}: field '{field}' = {value}: {reason}")]
    Motion {
        /// The file (or `<memory>`).
        source_name: String,
        /// The field, with its index (`angles[12][3]`, `names`).
        field: String,
        /// The offending value as text.
        value: String,
        /// Why it is refused.
        reason: String,
    },
    /// A setting is out of its range.
    #[error("simulation setting {name} = {value}: {reason}")]
    Setting {
        /// The setting's name (as in [`crate::SimSettings`]).
        name: &'static str,
        /// Its value as text.
        value: String,
        /// What is allowed.
        reason: String,
    },
    /// The model cannot be put into the engine (a moving body with no mass and nothing
    /// massive below it, a prismatic joint, no collision shape).
    #[error("robot '{robot}': {what}")]
    Model {
        /// The robot's name.
        robot: String,
        /// What is wrong.
        what: String,
    },
    /// The engine's state became non-finite: the simulation blew up.
    #[error("the simulation blew up at t = {time_s:.4} s: body '{body}' has a non-finite {what}")]
    BlowUp {
        /// Simulated time (s) of the step that produced it.
        time_s: f64,
        /// The URDF link of the body.
        body: String,
        /// Which quantity (position, velocity, joint angle).
        what: &'static str,
    },
}

/// Result with [`SimError`].
pub type Result<T> = std::result::Result<T, SimError>;
