//! Checks a trajectory before anything is written or played: shape, finiteness, time order,
//! phases, and every frame against the joints' position limits.
//!
//! Each refusal is a typed [`crate::Error`] naming the joint, the time and the value.

use std::collections::HashSet;

use super::trajectory::{JointBounds, Trajectory};
use crate::{Error, Result};

/// Tolerance (rad) on joint position limits: a frame may exceed a limit by this much.
pub const LIMIT_TOLERANCE_RAD: f64 = 1e-9;

/// Tolerance (s) on phases lying inside the trajectory's time range.
pub const PHASE_TOLERANCE_S: f64 = 1e-9;

impl Trajectory {
    /// Checks everything that does not need joint bounds: at least one joint and one frame,
    /// unique non-empty names, finite and strictly increasing times, rows of `names.len()` finite
    /// angles, and phases with finite `start_s <= end_s` inside the time range.
    pub fn validate_structure(&self) -> Result<()> {
        if self.names.is_empty() {
            return Err(Error::invalid_parameter(
                "names",
                "[]",
                "the trajectory has no joints",
            ));
        }
        let mut seen = HashSet::new();
        for name in &self.names {
            if name.trim().is_empty() {
                return Err(Error::invalid_parameter(
                    "names",
                    format!("{name:?}"),
                    "joint names must not be empty",
                ));
            }
            if !seen.insert(name.as_str()) {
                return Err(Error::invalid_parameter(
                    "names",
                    name,
                    "joint name appears twice",
                ));
            }
        }
        if self.times_s.is_empty() {
            return Err(Error::invalid_parameter(
                "times_s",
                "[]",
                "the trajectory has no frames",
            ));
        }
        if self.angles_rad.len() != self.times_s.len() {
            return Err(Error::Dimension {
                what: "trajectory rows (one per time)".to_string(),
                expected: self.times_s.len(),
                actual: self.angles_rad.len(),
            });
        }
        for (i, &t) in self.times_s.iter().enumerate() {
            if !t.is_finite() {
                return Err(Error::NonFinite {
                    field: format!("times_s[{i}]"),
                    value: t,
                });
            }
            if i > 0 && t <= self.times_s[i - 1] {
                return Err(Error::invalid_parameter(
                    format!("times_s[{i}]"),
                    format!("{t} s"),
                    format!(
                        "times must strictly increase, but the previous time is {} s",
                        self.times_s[i - 1]
                    ),
                ));
            }
        }
        for (i, (row, &t)) in self.angles_rad.iter().zip(&self.times_s).enumerate() {
            if row.len() != self.names.len() {
                return Err(Error::Dimension {
                    what: format!("trajectory row {i} (t = {t} s), one angle per joint"),
                    expected: self.names.len(),
                    actual: row.len(),
                });
            }
            for (name, &angle) in self.names.iter().zip(row) {
                if !angle.is_finite() {
                    return Err(Error::NonFinite {
                        field: format!("angle of {name} at t = {t} s (row {i})"),
                        value: angle,
                    });
                }
            }
        }
        self.validate_phases()
    }

    fn validate_phases(&self) -> Result<()> {
        let (Some(&first), Some(&last)) = (self.times_s.first(), self.times_s.last()) else {
            return Ok(());
        };
        for phase in &self.phases {
            for (field, value) in [("start_s", phase.start_s), ("end_s", phase.end_s)] {
                let field = format!("phase '{}' {field}", phase.name);
                if !value.is_finite() {
                    return Err(Error::NonFinite { field, value });
                }
                if value < first - PHASE_TOLERANCE_S || value > last + PHASE_TOLERANCE_S {
                    return Err(Error::OutOfRange {
                        field: format!("{field} (outside the trajectory's time range)"),
                        value,
                        min: first,
                        max: last,
                        unit: "s",
                    });
                }
            }
            if phase.end_s < phase.start_s {
                return Err(Error::invalid_parameter(
                    format!("phase '{}' end_s", phase.name),
                    format!("{} s", phase.end_s),
                    format!("ends before it starts ({} s)", phase.start_s),
                ));
            }
        }
        Ok(())
    }

    /// Checks the structure ([`Trajectory::validate_structure`]), the bounds themselves, that
    /// `bounds` and `names` name the same joints (a bound for a joint the trajectory lacks is a
    /// missing joint; a trajectory joint without a bound is an unknown joint), and that every
    /// frame lies within each joint's position limits (tolerance [`LIMIT_TOLERANCE_RAD`]).
    pub fn validate(&self, bounds: &[JointBounds]) -> Result<()> {
        self.validate_structure()?;
        let mut bound_of = vec![None; self.names.len()];
        for bound in bounds {
            check_bound(bound)?;
            let Some(j) = self.joint_index(&bound.name) else {
                return Err(Error::invalid_parameter(
                    "bounds",
                    &bound.name,
                    format!(
                        "missing joint: bounds are given for '{}' but the trajectory does not \
                         carry it (trajectory joints: {})",
                        bound.name,
                        self.names.join(", ")
                    ),
                ));
            };
            if bound_of[j].replace(bound).is_some() {
                return Err(Error::invalid_parameter(
                    "bounds",
                    &bound.name,
                    "bounds are given twice for this joint",
                ));
            }
        }
        let known = || {
            bounds
                .iter()
                .map(|b| b.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        };
        for (j, name) in self.names.iter().enumerate() {
            let Some(bound) = bound_of[j] else {
                return Err(Error::Unknown {
                    kind: "joint (no bounds given for it)",
                    name: name.clone(),
                    known: known(),
                });
            };
            for (i, (row, &t)) in self.angles_rad.iter().zip(&self.times_s).enumerate() {
                let angle = row[j];
                if bound.velocity_rad_s == 0.0
                    && (angle - self.angles_rad[0][j]).abs() > LIMIT_TOLERANCE_RAD
                {
                    return Err(Error::invalid_parameter(
                        format!("angle of {name} at t = {t} s (row {i})"),
                        angle,
                        format!(
                            "the joint's speed limit is 0 (it may not move), and it moves from \
                             {} rad at the first row",
                            self.angles_rad[0][j]
                        ),
                    ));
                }
                if angle < bound.lower_rad - LIMIT_TOLERANCE_RAD
                    || angle > bound.upper_rad + LIMIT_TOLERANCE_RAD
                {
                    return Err(Error::OutOfRange {
                        field: format!("angle of {name} at t = {t} s (row {i})"),
                        value: angle,
                        min: bound.lower_rad,
                        max: bound.upper_rad,
                        unit: "rad",
                    });
                }
            }
        }
        Ok(())
    }
}

/// A bound must be finite with `lower <= upper` and a speed limit that is not negative.
fn check_bound(bound: &JointBounds) -> Result<()> {
    for (field, value) in [
        ("lower_rad", bound.lower_rad),
        ("upper_rad", bound.upper_rad),
        ("velocity_rad_s", bound.velocity_rad_s),
    ] {
        if !value.is_finite() {
            return Err(Error::NonFinite {
                field: format!("bounds of {} {field}", bound.name),
                value,
            });
        }
    }
    if bound.lower_rad > bound.upper_rad {
        return Err(Error::invalid_parameter(
            format!("bounds of {}", bound.name),
            format!("[{}, {}] rad", bound.lower_rad, bound.upper_rad),
            "lower limit above upper limit",
        ));
    }
    if bound.velocity_rad_s < 0.0 {
        return Err(Error::invalid_parameter(
            format!("bounds of {} velocity_rad_s", bound.name),
            bound.velocity_rad_s,
            "must not be negative (0: a joint that does not move, as URDFs give a hand's \
             unactuated joints)",
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::super::trajectory::PhaseSpan;
    use super::*;

    fn bounds() -> Vec<JointBounds> {
        ["LAnklePitch", "RAnklePitch"]
            .iter()
            .map(|n| JointBounds {
                name: n.to_string(),
                lower_rad: -1.0,
                upper_rad: 0.9,
                velocity_rad_s: 6.0,
            })
            .collect()
    }

    fn good() -> Trajectory {
        Trajectory {
            names: vec!["LAnklePitch".into(), "RAnklePitch".into()],
            times_s: vec![0.0, 0.25, 0.5],
            angles_rad: vec![vec![0.0, 0.1], vec![0.5, -0.5], vec![0.0, 0.1]],
            phases: vec![PhaseSpan {
                name: "reach".into(),
                start_s: 0.0,
                end_s: 0.5,
            }],
            ..Default::default()
        }
    }

    fn refusal(edit: impl FnOnce(&mut Trajectory)) -> String {
        let mut traj = good();
        edit(&mut traj);
        traj.validate(&bounds()).unwrap_err().to_string()
    }

    #[test]
    fn accepts_a_good_trajectory_and_limits_with_tolerance() {
        good().validate(&bounds()).unwrap();
        let mut edge = good();
        edge.angles_rad[1][0] = 0.9 + 0.5 * LIMIT_TOLERANCE_RAD;
        edge.validate(&bounds()).unwrap();
    }

    #[test]
    fn refuses_each_fault_naming_joint_time_and_value() {
        let e = refusal(|t| t.angles_rad[1][1] = -1.2);
        assert!(
            e.contains("RAnklePitch") && e.contains("0.25 s") && e.contains("-1.2"),
            "{e}"
        );
        let e = refusal(|t| t.angles_rad[2][0] = f64::NAN);
        assert!(e.contains("LAnklePitch") && e.contains("0.5 s"), "{e}");
        let e = refusal(|t| t.angles_rad[2][0] = f64::INFINITY);
        assert!(e.contains("not a finite"), "{e}");
        let e = refusal(|t| t.times_s[2] = 0.25);
        assert!(e.contains("times_s[2]") && e.contains("strictly"), "{e}");
        let e = refusal(|t| {
            t.angles_rad[1].pop();
        });
        assert!(e.contains("row 1") && e.contains("expected 2"), "{e}");
        let e = refusal(|t| t.phases[0].end_s = 0.75);
        assert!(e.contains("reach") && e.contains("0.75"), "{e}");
        let e = refusal(|t| t.phases[0].start_s = -0.1);
        assert!(e.contains("reach"), "{e}");
    }

    #[test]
    fn refuses_missing_and_unknown_joints() {
        let mut fewer = good();
        fewer.names.pop();
        for row in &mut fewer.angles_rad {
            row.pop();
        }
        let e = fewer.validate(&bounds()).unwrap_err().to_string();
        assert!(
            e.contains("missing joint") && e.contains("RAnklePitch"),
            "{e}"
        );
        let mut extra = good();
        extra.names.push("RAnkelPitch".into());
        for row in &mut extra.angles_rad {
            row.push(0.0);
        }
        let e = extra.validate(&bounds()).unwrap_err();
        assert!(matches!(e, Error::Unknown { .. }), "{e}");
        assert!(e.to_string().contains("RAnkelPitch"));
    }

    #[test]
    fn refuses_bad_bounds() {
        let mut b = bounds();
        b[0].lower_rad = 2.0;
        assert!(good().validate(&b).is_err());
        let mut b = bounds();
        b[1].velocity_rad_s = -1.0;
        assert!(good().validate(&b).is_err());
        // A speed limit of 0: the joint may not move.
        let mut b = bounds();
        b[1].velocity_rad_s = 0.0;
        let e = good().validate(&b).unwrap_err().to_string();
        assert!(e.contains("RAnklePitch") && e.contains("0.25 s"), "{e}");
        let mut still = good();
        for row in &mut still.angles_rad {
            row[1] = 0.1;
        }
        still.validate(&b).unwrap();
        let mut b = bounds();
        b.push(b[0].clone());
        assert!(good().validate(&b).is_err());
    }
}
