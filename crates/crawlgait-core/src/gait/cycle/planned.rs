//! What a cycle's plan predicts beyond the joint angles, written into the trajectory's metadata
//! (`cycle.json`'s `metadata.planned`) so that a simulator or a report can compare with it.

use super::Cycle;
use crate::model::RobotModel;

impl Cycle {
    /// What the plan predicts beyond the joints, for a simulator or a report to compare with:
    /// the root link, the root body's placement per frame (`base_position_m` x, y, z and
    /// `base_rotation_xyzw` unit quaternions, world frame with the floor at z = 0) and, per
    /// segment, the frames that carry the robot (`supports`: frame name and how far below its
    /// origin the contact lies, `radius_m`).
    pub(super) fn planned_metadata(&self, robot: &RobotModel) -> serde_json::Value {
        let positions: Vec<[f64; 3]> = self
            .frames
            .iter()
            .map(|f| {
                let t = f.base.translation.vector;
                [t.x, t.y, t.z]
            })
            .collect();
        let rotations: Vec<[f64; 4]> = self
            .frames
            .iter()
            .map(|f| {
                let q = nalgebra::UnitQuaternion::from_rotation_matrix(&f.base.rotation);
                [q.i, q.j, q.k, q.w]
            })
            .collect();
        let supports: Vec<serde_json::Value> = self
            .segments
            .iter()
            .map(|segment| {
                let mut frames: Vec<(usize, f64)> = Vec::new();
                for frame in self.frames.iter().filter(|f| {
                    f.segment == segment.name
                        && f.time_s >= segment.start_s - 1e-9
                        && f.time_s <= segment.end_s + 1e-9
                }) {
                    for c in &frame.contacts {
                        if !frames.iter().any(|(id, _)| *id == c.frame) {
                            frames.push((c.frame, c.radius_m));
                        }
                    }
                }
                serde_json::json!({
                    "segment": segment.name,
                    "start_s": segment.start_s,
                    "end_s": segment.end_s,
                    "supports": frames
                        .iter()
                        .map(|(id, r)| serde_json::json!({
                            "frame": robot.frame(*id).name,
                            "radius_m": r,
                        }))
                        .collect::<Vec<_>>(),
                })
            })
            .collect();
        serde_json::json!({
            "root_link": robot.bodies()[0].name,
            "base_position_m": positions,
            "base_rotation_xyzw": rotations,
            "segments": supports,
        })
    }
}
