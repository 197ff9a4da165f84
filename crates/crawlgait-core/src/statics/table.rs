//! The pseudo-static torque table (seed section 4.3.1): joint torques per grid pose.
//!
//! A [`TorqueTable`] holds one [`PoseRecord`] per point of a [`Grid3`], in grid index order
//! (alpha fastest). The lead's statics QP fills it ("crawlgait quasi-static QP"); [`super::vrep`]
//! reads the thesis code's V-REP table into the same structure. Two file forms:
//!
//! * CSV ([`TorqueTable::to_csv`], for people and spreadsheets): see [`csv`] for the columns.
//!   Numbers are printed in shortest round-trip form, so values load back exactly; the grid keys
//!   are printed in degrees with 9 decimals (the exact grid travels in a `# grid:` comment).
//! * binary ([`TorqueTable::to_binary`], loads back bit-exactly): see [`binary`] for the layout.
//!
//! [`TorqueTable::load`] detects the format: binary magic, our CSV, or the V-REP text table.

pub mod binary;
pub mod csv;

use std::fmt;
use std::path::Path;
use std::str::FromStr;

use crate::statics::grid::Grid3;
use crate::{Error, Result};

/// The `source` of tables made by the crawlgait statics QP.
pub const SOURCE_CRAWLGAIT_QP: &str = "crawlgait quasi-static QP";

/// The outcome of computing one pose of the table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PoseStatus {
    /// Torques computed; they are finite.
    Ok,
    /// The pose is reachable but no admissible contact-force / torque solution exists.
    Infeasible,
    /// The closed chain cannot be closed at this triplet.
    Unreachable,
    /// No data for this pose (e.g. the first row of the V-REP table, read before settling).
    Missing,
}

impl PoseStatus {
    /// All statuses, in their binary code order (0..=3).
    pub const ALL: [PoseStatus; 4] = [
        PoseStatus::Ok,
        PoseStatus::Infeasible,
        PoseStatus::Unreachable,
        PoseStatus::Missing,
    ];

    /// The lowercase word used in files: `ok`, `infeasible`, `unreachable`, `missing`.
    pub fn as_str(self) -> &'static str {
        match self {
            PoseStatus::Ok => "ok",
            PoseStatus::Infeasible => "infeasible",
            PoseStatus::Unreachable => "unreachable",
            PoseStatus::Missing => "missing",
        }
    }

    /// Whether the pose has usable torques.
    pub fn is_ok(self) -> bool {
        self == PoseStatus::Ok
    }
}

impl fmt::Display for PoseStatus {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for PoseStatus {
    type Err = Error;
    fn from_str(word: &str) -> Result<Self> {
        PoseStatus::ALL
            .into_iter()
            .find(|s| s.as_str() == word)
            .ok_or_else(|| Error::Unknown {
                kind: "pose status",
                name: word.to_string(),
                known: "ok, infeasible, unreachable, missing".to_string(),
            })
    }
}

/// The data of one grid pose.
#[derive(Clone, Debug, PartialEq)]
pub struct PoseRecord {
    /// Whether the torques are usable.
    pub status: PoseStatus,
    /// Joint torques, N m, one per [`TorqueTable::torque_names`]; NaN when not computed.
    pub torques_nm: Vec<f64>,
    /// Joint angles, rad, one per [`TorqueTable::angle_names`] (e.g. the commanded joints).
    pub angles_rad: Vec<f64>,
    /// Contact forces `[fx, fy, fz]`, N, one per [`TorqueTable::contact_names`].
    pub contact_forces_n: Vec<[f64; 3]>,
    /// Names of the limits this pose violates (joint limits, torque limits, ...); no `;` or `,`.
    pub limit_violations: Vec<String>,
}

impl PoseRecord {
    /// A record with `status` and every number NaN, sized for a table's name lists.
    pub fn unknown(status: PoseStatus, torques: usize, angles: usize, contacts: usize) -> Self {
        PoseRecord {
            status,
            torques_nm: vec![f64::NAN; torques],
            angles_rad: vec![f64::NAN; angles],
            contact_forces_n: vec![[f64::NAN; 3]; contacts],
            limit_violations: Vec::new(),
        }
    }
}

/// The pseudo-static torque table: per-pose torques on a regular `[theta3, theta4, alpha]` grid.
#[derive(Clone, Debug, PartialEq)]
pub struct TorqueTable {
    /// The grid; `poses[i]` belongs to `grid.point(i)`.
    pub grid: Grid3,
    /// Which model made the table, e.g. [`SOURCE_CRAWLGAIT_QP`] or "V-REP/ODE (thesis code)".
    pub source: String,
    /// Joint names of the torque columns, e.g. `RAnklePitch`.
    pub torque_names: Vec<String>,
    /// Joint names of the angle columns.
    pub angle_names: Vec<String>,
    /// Contact names (e.g. `LToe`, `LElbow`).
    pub contact_names: Vec<String>,
    /// One record per grid point, in grid index order (alpha fastest).
    pub poses: Vec<PoseRecord>,
}

impl TorqueTable {
    /// A validated table (see [`TorqueTable::validate`]).
    pub fn new(
        grid: Grid3,
        source: impl Into<String>,
        torque_names: Vec<String>,
        angle_names: Vec<String>,
        contact_names: Vec<String>,
        poses: Vec<PoseRecord>,
    ) -> Result<Self> {
        let table = TorqueTable {
            grid,
            source: source.into(),
            torque_names,
            angle_names,
            contact_names,
            poses,
        };
        table.validate()?;
        Ok(table)
    }

    /// Checks the table is consistent: finite grid keys (finite `min` and `step > 0`, at least
    /// one node per axis), one pose per grid point, every pose's vectors as long as the name
    /// lists, names non-empty, unique and free of `,`, `;`, quotes and line breaks (so the CSV
    /// stays parseable), the source free of line breaks, and every `Ok` pose's torques finite (the
    /// interpolator relies on it).
    pub fn validate(&self) -> Result<()> {
        use rayon::prelude::*;
        self.validate_layout()?;
        if self.poses.len() != self.grid.len() {
            return Err(Error::Dimension {
                what: "torque table poses (one per grid point)".to_string(),
                expected: self.grid.len(),
                actual: self.poses.len(),
            });
        }
        // The first inconsistent pose in index order, whatever the thread count.
        match self
            .poses
            .par_iter()
            .enumerate()
            .find_map_first(|(index, pose)| self.validate_pose(index, pose).err())
        {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    /// The checks of [`Self::validate`] that do not read the poses: grid keys, source, names.
    pub(crate) fn validate_layout(&self) -> Result<()> {
        for (axis, name) in self.grid.axes().into_iter().zip(super::grid::AXIS_NAMES) {
            crate::error::ensure_finite(&format!("{name} axis min"), axis.min)?;
            crate::error::ensure_finite(&format!("{name} axis step"), axis.step)?;
            crate::error::ensure_finite(&format!("{name} axis max"), axis.max())?;
            if axis.step <= 0.0 || axis.count == 0 {
                return Err(Error::invalid_parameter(
                    format!("{name} axis"),
                    format!("step {} rad, count {}", axis.step, axis.count),
                    "needs step > 0 and at least one node",
                ));
            }
        }
        if self.source.contains(['\n', '\r']) {
            return Err(Error::invalid_parameter(
                "table source",
                &self.source,
                "no line breaks",
            ));
        }
        check_names("torque name", &self.torque_names)?;
        check_names("angle name", &self.angle_names)?;
        check_names("contact name", &self.contact_names)?;
        Ok(())
    }

    /// The checks of [`Self::validate`] on pose `index`: its vectors' lengths, its limit
    /// violations' names, and finite torques when it is `Ok`.
    pub(crate) fn validate_pose(&self, index: usize, pose: &PoseRecord) -> Result<()> {
        let lengths = [
            ("torques_nm", self.torque_names.len(), pose.torques_nm.len()),
            ("angles_rad", self.angle_names.len(), pose.angles_rad.len()),
            (
                "contact_forces_n",
                self.contact_names.len(),
                pose.contact_forces_n.len(),
            ),
        ];
        for (field, expected, actual) in lengths {
            if expected != actual {
                return Err(Error::Dimension {
                    what: format!("pose {index} {field}"),
                    expected,
                    actual,
                });
            }
        }
        for violation in &pose.limit_violations {
            check_name("limit violation", violation)?;
        }
        if pose.status.is_ok() {
            for (name, &value) in self.torque_names.iter().zip(&pose.torques_nm) {
                crate::error::ensure_finite_with(|| format!("pose {index} (ok) {name}_nm"), value)?;
            }
        }
        Ok(())
    }

    /// The column of a torque name.
    pub fn torque_index(&self, name: &str) -> Result<usize> {
        self.torque_names
            .iter()
            .position(|n| n == name)
            .ok_or_else(|| Error::Unknown {
                kind: "torque column",
                name: name.to_string(),
                known: self.torque_names.join(", "),
            })
    }

    /// The number of poses with status `Ok`.
    pub fn ok_count(&self) -> usize {
        self.poses.iter().filter(|p| p.status.is_ok()).count()
    }

    /// Writes [`TorqueTable::to_csv`] to `path` atomically.
    pub fn write_csv(&self, path: &Path) -> Result<()> {
        crate::io::write_atomic(path, self.to_csv().as_bytes())
    }

    /// Writes [`TorqueTable::to_binary`] to `path` atomically.
    pub fn write_binary(&self, path: &Path) -> Result<()> {
        crate::io::write_atomic(path, &self.to_binary())
    }

    /// Reads a table from `path`, detecting the format: the binary magic ([`binary::MAGIC`]),
    /// our CSV (a `#` comment line or the `theta3_deg,` header first), or else the thesis code's
    /// 14-column V-REP text table ([`super::vrep`]).
    pub fn load(path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|e| Error::io("reading", path, e))?;
        let name = path.display().to_string();
        if bytes.starts_with(&binary::MAGIC) {
            return Self::from_binary(&bytes, &name);
        }
        let text = String::from_utf8(bytes).map_err(|e| Error::FileFormat {
            path: name.clone(),
            line: 0,
            message: format!(
                "neither the binary table magic nor UTF-8 text (invalid byte at offset {})",
                e.utf8_error().valid_up_to()
            ),
        })?;
        let first = text.trim_start_matches('\u{feff}').trim_start();
        if first.starts_with('#') || first.starts_with(csv::KEY_COLUMNS[0]) {
            Self::from_csv(&text, &name)
        } else {
            super::vrep::parse_vrep_table(&text, &name)
        }
    }
}

fn check_names(kind: &str, names: &[String]) -> Result<()> {
    for (i, name) in names.iter().enumerate() {
        check_name(kind, name)?;
        if names[..i].contains(name) {
            return Err(Error::invalid_parameter(kind, name, "duplicate name"));
        }
    }
    Ok(())
}

fn check_name(kind: &str, name: &str) -> Result<()> {
    if name.is_empty() || name.contains([',', ';', '"', '\n', '\r']) {
        return Err(Error::invalid_parameter(
            kind,
            name,
            "names must be non-empty without , ; \" or line breaks",
        ));
    }
    Ok(())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::statics::grid::GridAxis;

    /// A small table on a 4 x 5 x 6 grid with torques `f(theta3, theta4, alpha)` per channel,
    /// two angles, one contact, and a few non-Ok poses when `with_gaps`.
    pub(crate) fn sample_table(with_gaps: bool) -> TorqueTable {
        let grid = Grid3::new(
            GridAxis::from_range(-0.1, 0.5, 0.2).unwrap(),
            GridAxis::from_range(-0.5, 0.3, 0.2).unwrap(),
            GridAxis::from_range(-1.5, -0.5, 0.2).unwrap(),
        );
        let poses = (0..grid.len())
            .map(|i| {
                let [a, b, c] = grid.point(i);
                let status = match (with_gaps, i % 17) {
                    (true, 3) => PoseStatus::Infeasible,
                    (true, 5) => PoseStatus::Missing,
                    (true, 11) => PoseStatus::Unreachable,
                    _ => PoseStatus::Ok,
                };
                let mut pose = PoseRecord {
                    status,
                    torques_nm: vec![1.0 + a - 2.0 * b * c, 0.1 / 3.0 + a * b * c, -c * c],
                    angles_rad: vec![a + b, std::f64::consts::PI * c],
                    contact_forces_n: vec![[a, 1e-20 * b, 12345.678 * c]],
                    limit_violations: Vec::new(),
                };
                if !status.is_ok() {
                    pose.torques_nm = vec![f64::NAN; 3];
                    pose.limit_violations = vec!["RKneePitch".into(), "torque".into()];
                }
                pose
            })
            .collect();
        let names = |list: &[&str]| list.iter().map(|s| s.to_string()).collect();
        TorqueTable::new(
            grid,
            SOURCE_CRAWLGAIT_QP,
            names(&["RAnklePitch", "RKneePitch", "RHipPitch"]),
            names(&["RKneePitch", "RShoulderPitch"]),
            names(&["RToe"]),
            poses,
        )
        .unwrap()
    }

    #[test]
    fn status_words_round_trip() {
        for status in PoseStatus::ALL {
            assert_eq!(status.to_string().parse::<PoseStatus>().unwrap(), status);
        }
        assert!("OK".parse::<PoseStatus>().is_err());
    }

    #[test]
    fn validate_catches_inconsistencies() {
        let table = sample_table(true);
        let mut t = table.clone();
        t.poses.pop();
        assert!(matches!(t.validate(), Err(Error::Dimension { .. })));
        let mut t = table.clone();
        t.poses[7].angles_rad.push(0.0);
        assert!(t.validate().unwrap_err().to_string().contains("pose 7"));
        let mut t = table.clone();
        t.poses[0].torques_nm[1] = f64::NAN;
        assert!(matches!(t.validate(), Err(Error::NonFinite { .. })));
        let mut t = table.clone();
        t.grid.alpha.min = f64::NAN;
        assert!(matches!(t.validate(), Err(Error::NonFinite { .. })));
        let mut t = table.clone();
        t.torque_names[1] = "RAnklePitch".into();
        assert!(t.validate().unwrap_err().to_string().contains("duplicate"));
        let mut t = table;
        t.contact_names[0] = "a,b".into();
        assert!(t.validate().is_err());
    }

    #[test]
    fn torque_index_names_known_columns() {
        let table = sample_table(false);
        assert_eq!(table.torque_index("RHipPitch").unwrap(), 2);
        let err = table.torque_index("LHipPitch").unwrap_err().to_string();
        assert!(
            err.contains("LHipPitch") && err.contains("RAnklePitch"),
            "{err}"
        );
    }
}
