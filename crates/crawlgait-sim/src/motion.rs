//! A motion file made playable on a robot: every motor's target over time, in model order, and
//! what the plan predicted (the root's path, each segment's supports, the distance per cycle).

use std::path::Path;

use crawlgait_core::export::Trajectory;
use crawlgait_core::export::json::read_json;
use crawlgait_core::kinematics::forward::forward_kinematics;
use crawlgait_core::model::{RobotModel, Workspace};
use nalgebra::{IsometryMatrix3, Quaternion, Rotation3, Translation3, UnitQuaternion, Vector3};
use serde_json::Value;

use crate::error::{Result, SimError};

/// Slack (rad) allowed beyond a joint's position limit in a motion file.
pub const MOTION_LIMIT_TOLERANCE_RAD: f64 = 1e-6;

/// One segment of the plan and the frames that should carry the robot in it.
#[derive(Debug, Clone, PartialEq)]
pub struct PlannedSegment {
    /// The segment's name.
    pub name: String,
    /// Start (s).
    pub start_s: f64,
    /// End (s).
    pub end_s: f64,
    /// The supporting frames: model frame index and how far below its origin the contact lies.
    pub supports: Vec<(usize, f64)>,
}

/// What the motion's plan predicted, from `metadata.planned` of a crawlgait trajectory.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// The root body's placement at every frame.
    pub base: Vec<IsometryMatrix3<f64>>,
    /// The segments and their supports.
    pub segments: Vec<PlannedSegment>,
}

/// A motion ready to be played on one robot.
#[derive(Debug, Clone)]
pub struct Motion {
    /// Where it came from (a path, or `<memory>`).
    pub source: String,
    /// Frame times (s), strictly increasing, starting at 0.
    pub times_s: Vec<f64>,
    /// Per frame, every joint of the model (rad), model order, mimic joints enforced.
    pub q: Vec<Vec<f64>>,
    /// The segments (named time spans); from the plan, or the file's phases without supports.
    pub segments: Vec<PlannedSegment>,
    /// The plan's root path, when the file has one.
    pub planned_base: Option<Vec<IsometryMatrix3<f64>>>,
    /// The predicted forward distance per cycle (m), from `metadata.forward_distance_m`.
    pub forward_distance_m: Option<f64>,
}

fn refuse(
    source: &str,
    field: impl Into<String>,
    value: impl ToString,
    reason: impl Into<String>,
) -> SimError {
    SimError::Motion {
        source_name: source.to_string(),
        field: field.into(),
        value: value.to_string(),
        reason: reason.into(),
    }
}

impl Motion {
    /// Reads a crawlgait trajectory JSON file (`cycle.json`) for `model`.
    pub fn read(path: &Path, model: &RobotModel) -> Result<Motion> {
        let trajectory = read_json(path)?;
        Motion::from_trajectory(&trajectory, model, &path.display().to_string())
    }

    /// Checks `trajectory` against `model` and makes it playable: every motor joint present
    /// by name and no unknown name, every frame within the position limits, times from 0.
    pub fn from_trajectory(
        trajectory: &Trajectory,
        model: &RobotModel,
        source: &str,
    ) -> Result<Motion> {
        trajectory
            .validate_structure()
            .map_err(|e| refuse(source, "trajectory", "", e.to_string()))?;
        let mut column = vec![None; model.nq()];
        for (k, name) in trajectory.names.iter().enumerate() {
            let j = model.joint_id(name).map_err(|_| {
                refuse(
                    source,
                    format!("names[{k}]"),
                    format!("{name:?}"),
                    format!("no such joint in robot '{}'", model.name()),
                )
            })?;
            column[j] = Some(k);
        }
        for (j, joint) in model.joints().iter().enumerate() {
            if column[j].is_none() && joint.mimic.is_none() {
                return Err(refuse(
                    source,
                    "names",
                    format!("(no {:?})", joint.name),
                    format!(
                        "joint '{}' of robot '{}' is missing",
                        joint.name,
                        model.name()
                    ),
                ));
            }
        }
        let t0 = trajectory.times_s[0];
        let mut q = Vec::with_capacity(trajectory.times_s.len());
        for (i, row) in trajectory.angles_rad.iter().enumerate() {
            let mut frame = vec![0.0; model.nq()];
            for (j, joint) in model.joints().iter().enumerate() {
                if let Some(k) = column[j] {
                    let value = row[k];
                    let l = joint.limits;
                    if joint.mimic.is_none() && !l.contains(value, MOTION_LIMIT_TOLERANCE_RAD) {
                        return Err(refuse(
                            source,
                            format!(
                                "angles[{i}][{k}] ({} at t = {} s)",
                                joint.name, trajectory.times_s[i]
                            ),
                            format!("{value} rad"),
                            format!("beyond the joint's limits [{}, {}] rad", l.lower, l.upper),
                        ));
                    }
                    frame[j] = value;
                }
            }
            model.enforce_mimic(&mut frame);
            q.push(frame);
        }
        let times_s: Vec<f64> = trajectory.times_s.iter().map(|t| t - t0).collect();
        let meta = &trajectory.metadata;
        // The metadata's distance is per planned cycle; a file of several cycles plays them all
        // as one.
        let planned_cycles = meta
            .get("cycles")
            .and_then(Value::as_u64)
            .unwrap_or(1)
            .max(1);
        let forward_distance_m = meta
            .get("forward_distance_m")
            .and_then(Value::as_f64)
            .map(|d| d * planned_cycles as f64);
        let plan = meta
            .get("planned")
            .map(|p| read_plan(p, model, source, times_s.len(), t0))
            .transpose()?;
        let segments = match &plan {
            Some(plan) => plan.segments.clone(),
            None => trajectory
                .phases
                .iter()
                .map(|p| PlannedSegment {
                    name: p.name.clone(),
                    start_s: p.start_s - t0,
                    end_s: p.end_s - t0,
                    supports: Vec::new(),
                })
                .collect(),
        };
        Ok(Motion {
            source: source.to_string(),
            times_s,
            q,
            segments,
            planned_base: plan.map(|p| p.base),
            forward_distance_m,
        })
    }

    /// Duration (s) of one play of the motion.
    pub fn duration_s(&self) -> f64 {
        self.times_s.last().copied().unwrap_or(0.0)
    }

    /// Whether the last frame equals the first (within 1e-6 rad), so the motion can repeat.
    pub fn is_cycle(&self) -> bool {
        match (self.q.first(), self.q.last()) {
            (Some(a), Some(b)) => a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-6),
            _ => false,
        }
    }

    /// The segment containing time `t` (s) of one play, if any.
    pub fn segment_at(&self, t: f64) -> Option<usize> {
        self.segments
            .iter()
            .position(|s| t >= s.start_s && t < s.end_s)
            .or_else(|| {
                let last = self.segments.len().checked_sub(1)?;
                (t >= self.segments[last].start_s).then_some(last)
            })
    }

    /// Targets at time `t` within one play: positions interpolated linearly between frames,
    /// velocities the slope of that interval (velocity feed-forward).
    pub fn targets(&self, t: f64, q: &mut [f64], v: &mut [f64]) {
        let n = self.times_s.len();
        if n == 1 || t <= 0.0 {
            q.copy_from_slice(&self.q[0]);
            v.fill(0.0);
            return;
        }
        if t >= self.times_s[n - 1] {
            q.copy_from_slice(&self.q[n - 1]);
            v.fill(0.0);
            return;
        }
        let i = self
            .times_s
            .partition_point(|&x| x <= t)
            .saturating_sub(1)
            .min(n - 2);
        let (t0, t1) = (self.times_s[i], self.times_s[i + 1]);
        let u = (t - t0) / (t1 - t0);
        for j in 0..q.len() {
            let (a, b) = (self.q[i][j], self.q[i + 1][j]);
            q[j] = a + u * (b - a);
            v[j] = (b - a) / (t1 - t0);
        }
    }

    /// Where the root starts: the plan's first placement, or (for a motion without a plan) face
    /// down along +x (the root's x axis pointing down, its z axis forward) with the lowest
    /// collision shape on the floor.
    pub fn start_placement(&self, model: &RobotModel) -> IsometryMatrix3<f64> {
        if let Some(base) = self.planned_base.as_ref().and_then(|b| b.first()) {
            return *base;
        }
        let prone = IsometryMatrix3::from_parts(
            Translation3::identity(),
            Rotation3::from_axis_angle(&Vector3::y_axis(), std::f64::consts::FRAC_PI_2),
        );
        let mut ws = Workspace::new(model);
        forward_kinematics(model, &mut ws, &prone, &self.q[0]);
        let lowest = crate::measure::lowest_point(model, &ws);
        IsometryMatrix3::from_parts(Translation3::new(0.0, 0.0, -lowest), prone.rotation)
    }
}

fn read_plan(
    planned: &Value,
    model: &RobotModel,
    source: &str,
    frames: usize,
    t0: f64,
) -> Result<Plan> {
    let field = |name: &str| {
        planned.get(name).ok_or_else(|| {
            refuse(
                source,
                format!("metadata.planned.{name}"),
                "missing",
                "required in a plan",
            )
        })
    };
    let numbers = |value: &Value, name: String, len: usize| -> Result<Vec<f64>> {
        let row = value.as_array().filter(|r| r.len() == len).ok_or_else(|| {
            refuse(
                source,
                name.clone(),
                value,
                format!("expected {len} numbers"),
            )
        })?;
        row.iter()
            .enumerate()
            .map(|(k, x)| {
                x.as_f64()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| refuse(source, format!("{name}[{k}]"), x, "not a finite number"))
            })
            .collect()
    };
    let positions = field("base_position_m")?
        .as_array()
        .filter(|a| a.len() == frames)
        .ok_or_else(|| {
            refuse(
                source,
                "metadata.planned.base_position_m",
                "",
                format!("expected {frames} rows, one per frame"),
            )
        })?;
    let rotations = field("base_rotation_xyzw")?
        .as_array()
        .filter(|a| a.len() == frames)
        .ok_or_else(|| {
            refuse(
                source,
                "metadata.planned.base_rotation_xyzw",
                "",
                format!("expected {frames} rows, one per frame"),
            )
        })?;
    let mut base = Vec::with_capacity(frames);
    for (i, (p, r)) in positions.iter().zip(rotations).enumerate() {
        let p = numbers(p, format!("metadata.planned.base_position_m[{i}]"), 3)?;
        let r = numbers(r, format!("metadata.planned.base_rotation_xyzw[{i}]"), 4)?;
        let quaternion = Quaternion::new(r[3], r[0], r[1], r[2]);
        let norm = quaternion.norm();
        if (norm - 1.0).abs() > 1e-6 {
            return Err(refuse(
                source,
                format!("metadata.planned.base_rotation_xyzw[{i}]"),
                format!("{r:?}"),
                format!("not a unit quaternion (norm {norm})"),
            ));
        }
        base.push(IsometryMatrix3::from_parts(
            Translation3::new(p[0], p[1], p[2]),
            UnitQuaternion::from_quaternion(quaternion).to_rotation_matrix(),
        ));
    }
    let segments_value = field("segments")?
        .as_array()
        .ok_or_else(|| refuse(source, "metadata.planned.segments", "", "expected a list"))?;
    let mut segments = Vec::with_capacity(segments_value.len());
    for (i, s) in segments_value.iter().enumerate() {
        let at = |k: &str| format!("metadata.planned.segments[{i}].{k}");
        let name = s.get("segment").and_then(Value::as_str).ok_or_else(|| {
            refuse(
                source,
                at("segment"),
                s.get("segment").unwrap_or(&Value::Null),
                "expected a name",
            )
        })?;
        let time = |k: &str| {
            s.get(k)
                .and_then(Value::as_f64)
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    refuse(
                        source,
                        at(k),
                        s.get(k).unwrap_or(&Value::Null),
                        "expected a finite time in s",
                    )
                })
        };
        let (start, end) = (time("start_s")? - t0, time("end_s")? - t0);
        let mut supports = Vec::new();
        for (k, c) in s
            .get("supports")
            .and_then(Value::as_array)
            .into_iter()
            .flatten()
            .enumerate()
        {
            let frame = c.get("frame").and_then(Value::as_str).ok_or_else(|| {
                refuse(
                    source,
                    format!("{}[{k}].frame", at("supports")),
                    c,
                    "expected a frame name",
                )
            })?;
            let id = model.frame_id(frame).map_err(|_| {
                refuse(
                    source,
                    format!("{}[{k}].frame", at("supports")),
                    frame,
                    format!("no such frame in robot '{}'", model.name()),
                )
            })?;
            let radius = c
                .get("radius_m")
                .and_then(Value::as_f64)
                .filter(|r| r.is_finite() && *r >= 0.0)
                .ok_or_else(|| {
                    refuse(
                        source,
                        format!("{}[{k}].radius_m", at("supports")),
                        c,
                        "expected a radius >= 0 in m",
                    )
                })?;
            supports.push((id, radius));
        }
        segments.push(PlannedSegment {
            name: name.to_string(),
            start_s: start,
            end_s: end,
            supports,
        });
    }
    Ok(Plan { base, segments })
}
