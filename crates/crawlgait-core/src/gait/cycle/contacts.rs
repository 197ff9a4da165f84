//! The floor contacts of the cycle's segments: toes, forearms and the trunk's supports (its
//! edge frames and the centres of trunk-rigid spheres, named in the robot profile).

use super::super::frames::ActiveContact;
use crate::kinematics::crawl_model::CrawlModel;
use crate::kinematics::forward::frame_placement;
use crate::model::{RobotModel, Workspace};
use crate::{Error, Result};

pub(super) struct Contacts {
    pub(super) toes: Vec<ActiveContact>,
    pub(super) forearms: Vec<ActiveContact>,
    pub(super) trunk_edge: Vec<ActiveContact>,
    /// The hip spheres' centres with their radii (none when the robot lacks the frames).
    pub(super) hips: Vec<ActiveContact>,
}

impl Contacts {
    pub(super) fn closed_chain(&self) -> Vec<ActiveContact> {
        [self.toes.clone(), self.forearms.clone()].concat()
    }
}

pub(super) fn contacts(model: &CrawlModel) -> Result<Contacts> {
    let point = |frame: usize, radius_m: f64| ActiveContact { frame, radius_m };
    let f = &model.frames;
    let toes = f.toes.iter().flatten().map(|&id| point(id, 0.0)).collect();
    let forearms = f
        .forearms
        .iter()
        .flatten()
        .map(|&id| point(id, model.geometry.elbow_height))
        .collect();
    let trunk_edge = f.trunk_edge.iter().map(|&id| point(id, 0.0)).collect();
    let mut hips = Vec::new();
    for &id in &f.trunk_spheres {
        let name = &model.robot.frame(id).name;
        let given = model.profile.frames.get(name).and_then(|f| f.radius_m);
        let radius = sphere_radius_at(&model.robot, id)
            .or(given)
            .ok_or_else(|| {
                Error::invalid_parameter(
                    "contacts.trunk_spheres",
                    name,
                    "names a frame that is not the centre of a sphere collision shape and has no \
                 radius_m in the profile's [frames]",
                )
            })?;
        hips.push(point(id, radius));
    }
    if f.trunk_edge.is_empty() {
        return Err(Error::invalid_parameter(
            "contacts.trunk_edge",
            "[]",
            format!(
                "the crawl cycle rests the prone trunk on frames on its lower front edge; the \
                 profile of {} names none (the Nao's: the torso box's two lower front corners)",
                model.robot.name()
            ),
        ));
    }
    Ok(Contacts {
        toes,
        forearms,
        trunk_edge,
        hips,
    })
}

/// The radius of the sphere collision shape centred on frame `id`, if there is one.
pub(super) fn sphere_radius_at(robot: &RobotModel, id: usize) -> Option<f64> {
    let frame = robot.frame(id);
    robot.collisions().iter().find_map(|c| match c.shape {
        crate::model::Shape::Sphere { radius }
            if c.body == frame.body
                && (c.placement.translation.vector - frame.placement.translation.vector).norm()
                    < 1e-9 =>
        {
            Some(radius)
        }
        _ => None,
    })
}

/// The sagittal point `[x, z]` (world) of a support set: the mean of its frames' origins.
pub(super) fn support_point(model: &CrawlModel, ws: &Workspace, set: &[ActiveContact]) -> [f64; 2] {
    let mut sum = [0.0; 2];
    for c in set {
        let p = frame_placement(&model.robot, ws, c.frame)
            .translation
            .vector;
        sum[0] += p.x;
        sum[1] += p.z;
    }
    let n = set.len().max(1) as f64;
    [sum[0] / n, sum[1] / n]
}
