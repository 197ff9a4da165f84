//! The library's one error type.
//!
//! Variants carry the values needed to debug (file, element, field, value). Infeasibility and
//! non-convergence are *results* (statuses), not errors: an error means the input was wrong or a
//! file could not be read or written.

use std::path::PathBuf;

/// Everything that can go wrong in `crawlgait-core`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A file could not be read or written.
    #[error("{action} {path:?}")]
    Io {
        /// What was being done ("reading", "writing", "renaming").
        action: &'static str,
        /// The file.
        path: PathBuf,
        /// The operating system's error.
        #[source]
        source: std::io::Error,
    },
    /// A URDF document is not well-formed XML or not a URDF.
    #[error("{source_name}: malformed URDF: {message}")]
    UrdfSyntax {
        /// The file name (or `<embedded nao>`).
        source_name: String,
        /// What the parser said.
        message: String,
    },
    /// A robot model element has an invalid value.
    #[error("{source_name}: {element} '{name}': {field} = {value}: {reason}")]
    InvalidModel {
        /// The file name (or `<embedded nao>`).
        source_name: String,
        /// `link`, `joint`, `robot`, `profile`...
        element: &'static str,
        /// The element's name.
        name: String,
        /// The offending field, e.g. `inertial/mass`.
        field: String,
        /// The offending value as written.
        value: String,
        /// Why it is refused.
        reason: String,
    },
    /// Several problems in one robot file, all reported at once (one per line).
    #[error("{source_name}: {} problems:{}", .problems.len(), .problems.iter().map(|p| format!("\n  - {p}")).collect::<String>())]
    UrdfProblems {
        /// The file name.
        source_name: String,
        /// Each problem, as a sentence naming the element, field and value.
        problems: Vec<String>,
    },
    /// A link's inertia is not physically valid where a result depends on it (simulation,
    /// inverse dynamics).
    #[error("{source_name}: {purpose} needs physically valid inertias, and {}: repair them with --repair-inertia (the nearest valid tensor; each change is reported) or fix the URDF", .problems.join("; "))]
    InvalidInertia {
        /// The file name.
        source_name: String,
        /// What needs the inertias.
        purpose: String,
        /// Per link, what is wrong.
        problems: Vec<String>,
    },
    /// No single toe-to-elbow distance closes every pose of the grid the default distance is
    /// chosen over (the seed's Table 1 for the Nao): the robot needs its own grid and d_e.
    #[error(
        "invalid --elbow-distance = the default (the middle of the grid's common interval): no single toe-to-elbow distance closes every pose of the (theta3, theta4, alpha) grid with the joints above the floor (the chain spans at most {reach_m:.4} m); give --elbow-distance M and a grid this robot reaches (--theta3/--theta4/--alpha; `crawlgait feasibility` maps them)"
    )]
    GridUnreachable {
        /// The longest distance the chain spans (m).
        reach_m: f64,
    },
    /// A name that does not exist (joint, link, frame, robot, optimizer, ...).
    #[error("unknown {kind} '{name}'{}", if .known.is_empty() { String::new() } else { format!(" (known: {})", .known) })]
    Unknown {
        /// What kind of thing was looked up.
        kind: &'static str,
        /// The name that was not found.
        name: String,
        /// A comma-separated list of valid names, or empty.
        known: String,
    },
    /// A number that must be finite is NaN or infinite.
    #[error("{field} = {value} is not a finite number")]
    NonFinite {
        /// Which input.
        field: String,
        /// The value.
        value: f64,
    },
    /// A number outside its allowed range.
    #[error("{field} = {value} {unit} is outside the allowed range [{min}, {max}] {unit}")]
    OutOfRange {
        /// Which input.
        field: String,
        /// The value.
        value: f64,
        /// Smallest allowed value.
        min: f64,
        /// Largest allowed value.
        max: f64,
        /// The unit of all three numbers.
        unit: &'static str,
    },
    /// A kinematic target the chain cannot reach.
    #[error(
        "{what} is unreachable: distance {distance:.6} m, reachable range [{reach_min:.6}, {reach_max:.6}] m"
    )]
    Unreachable {
        /// Which chain and target.
        what: String,
        /// The distance that would have to be spanned.
        distance: f64,
        /// The shortest distance the chain can span.
        reach_min: f64,
        /// The longest distance the chain can span.
        reach_max: f64,
    },
    /// An arm of the numerical arm solver that cannot lay its forearm on the floor where the
    /// closed chain puts the elbow: which arm, and the closest it gets (which constraint is
    /// missed by how much, the joints there against their limits).
    #[error("the {side} forearm cannot lie flat on the floor along +x: {reason}")]
    ArmUnreachable {
        /// "left" or "right".
        side: &'static str,
        /// What is missed, by how much, and the joints at the closest configuration.
        reason: String,
    },
    /// A data file (table, gait, trajectory, config) is corrupt or of the wrong shape.
    #[error("{path}:{line}: {message}")]
    FileFormat {
        /// The file.
        path: String,
        /// 1-based line (0 when not line-oriented).
        line: usize,
        /// What is wrong, naming the field and value.
        message: String,
    },
    /// A parameter or setting with an invalid value.
    #[error("invalid {name} = {value}: {reason}")]
    InvalidParameter {
        /// The parameter's name as the user knows it.
        name: String,
        /// The value as given.
        value: String,
        /// Why it is refused.
        reason: String,
    },
    /// Vectors or tables of the wrong length.
    #[error("{what}: expected {expected} values, got {actual}")]
    Dimension {
        /// What was being built.
        what: String,
        /// Expected length.
        expected: usize,
        /// Actual length.
        actual: usize,
    },
    /// A numerical solver failed for a reason that is not a result status.
    #[error("{what}: solver failed: {message}")]
    Solver {
        /// Which computation.
        what: String,
        /// What went wrong.
        message: String,
    },
    /// A robot profile could not be drafted from a robot model: what the draft needs and did not
    /// find in the kinematic tree or its collision shapes.
    #[error("{source_name}: cannot draft a profile for robot '{robot}': {missing}")]
    ProfileDraft {
        /// The robot's file (or `<embedded nao>`).
        source_name: String,
        /// The robot's name.
        robot: String,
        /// What is missing, naming the links and joints that were looked at.
        missing: String,
    },
    /// A kinematic solution exists but puts a joint at or below the floor (the crawling surface).
    #[error(
        "{what}: joint '{joint}' at height {height:.6} m is not above the floor at {floor:.6} m"
    )]
    BelowFloor {
        /// Which chain and target.
        what: String,
        /// The lowest joint of the best solution (e.g. `ankle`, `middle joint`).
        joint: String,
        /// That joint's height.
        height: f64,
        /// The floor height it must stay strictly above.
        floor: f64,
    },
}

/// `Result` with [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// Shorthand for [`Error::Io`].
    pub fn io(action: &'static str, path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Error::Io {
            action,
            path: path.into(),
            source,
        }
    }

    /// Shorthand for [`Error::InvalidParameter`].
    pub fn invalid_parameter(
        name: impl Into<String>,
        value: impl ToString,
        reason: impl Into<String>,
    ) -> Self {
        Error::InvalidParameter {
            name: name.into(),
            value: value.to_string(),
            reason: reason.into(),
        }
    }
}

/// As [`ensure_finite`], with the field's name made only for the error: for checks that run
/// on every value of a table or every solve, where formatting each name costs more than the
/// check.
pub fn ensure_finite_with(field: impl FnOnce() -> String, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        ensure_finite(&field(), value)
    }
}

/// Returns [`Error::NonFinite`] unless `value` is finite.
pub fn ensure_finite(field: &str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(Error::NonFinite {
            field: field.to_string(),
            value,
        })
    }
}
