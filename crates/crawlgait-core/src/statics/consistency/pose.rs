//! A crawl pose from a table's own joint angles, not from our closed-chain solve.
//!
//! A foreign table (the thesis's V-REP file) records the pitch joints it commanded: ankle, knee,
//! hip and shoulder, one side. Its chain was closed with its own toe-to-elbow distance (430 mm in
//! the thesis code) and, on some rows, the other root of the chain. To judge its torques the pose
//! must be *its* pose: here the four joint angles are set on both sides of our robot, the planar
//! angles `theta2..theta5` follow from the profile's joint signs and offsets
//! ([`CrawlModel::joint_to_planar`]), and the rigid toe-to-elbow chain is turned about the toe
//! (`theta1`) until the elbow axis is at its height `h_e` above the floor with the elbow ahead of
//! the toe. The elbow distance `d_e` is then whatever these angles give on our links; the arms,
//! wrists and every other joint follow from our model as for any crawl pose
//! ([`configuration_of_planar`]).

use nalgebra::{Unit, Vector3};

use crate::kinematics::center_of_mass::center_of_mass;
use crate::kinematics::closed_chain::ClosedChainPose;
use crate::kinematics::crawl_model::{CrawlModel, wrap_angle};
use crate::kinematics::crawl_pose::{
    ContactPoint, LIMIT_TOLERANCE, closed_chain_contacts, configuration_of_planar,
};
use crate::model::Workspace;
use crate::statics::quasi_static::Contact;
use crate::{Error, Result};

/// Where a pose built from joint angles ended up.
#[derive(Debug, Clone, PartialEq)]
pub struct JointAnglePose {
    /// The planar pose (toe at the origin), `theta1` chosen to put the elbow on the floor.
    pub planar: ClosedChainPose,
    /// The toe-to-elbow distance these angles give on our links (m).
    pub elbow_distance_m: f64,
    /// Whether ankle, knee, hip and shoulder are all above the floor (false: the angles do not
    /// describe a pose resting on toes and elbows, e.g. the chain's other root folded under it).
    pub above_floor: bool,
    /// Joints beyond their URDF limits (names): a position-controlled simulator cannot have held
    /// such a pose as commanded.
    pub limit_violations: Vec<String>,
}

/// Sets `q` and `workspace` (forward kinematics and centre of mass) to the crawl pose with the
/// pitch joints `[ankle, knee, hip, shoulder]` at `joint_angles_rad` on both sides, and fills
/// `contacts` (toes and forearms, floor normal +z). Errors for non-finite angles or a chain
/// whose toe and elbow coincide.
pub fn pose_from_joint_angles(
    model: &CrawlModel,
    joint_angles_rad: [f64; 4],
    workspace: &mut Workspace,
    q: &mut [f64],
    contact_points: &mut Vec<ContactPoint>,
    contacts: &mut Vec<Contact>,
) -> Result<JointAnglePose> {
    for (name, value) in ["ankle", "knee", "hip", "shoulder"]
        .iter()
        .zip(joint_angles_rad)
    {
        crate::error::ensure_finite(&format!("{name} pitch angle"), value)?;
    }
    let mut theta = [0.0; 5];
    for i in 0..4 {
        theta[i + 1] = wrap_angle(model.joint_to_planar(i, joint_angles_rad[i]));
    }
    let unturned = model.chain.forward(theta)[5];
    let reach = unturned[0].hypot(unturned[1]);
    let height = model.chain.elbow_height;
    if reach <= height {
        return Err(Error::Unreachable {
            what: "elbow on the floor from the given joint angles".into(),
            distance: reach,
            reach_min: height,
            reach_max: f64::INFINITY,
        });
    }
    // Turn the chain about the toe: the elbow at angle asin(h_e / r), ahead of the toe.
    let phi = unturned[1].atan2(unturned[0]);
    theta[0] = wrap_angle((height / reach).asin() - phi);
    let planar = ClosedChainPose {
        theta,
        points: model.chain.forward(theta),
    };
    let elbow_distance_m = planar.points[5][0];
    configuration_of_planar(model, workspace, &planar, 0.0, q)?;
    center_of_mass(&model.robot, workspace);
    closed_chain_contacts(model, workspace, contact_points);
    floor_contacts(contact_points, contacts);
    Ok(JointAnglePose {
        above_floor: planar.is_above_floor(),
        planar,
        elbow_distance_m,
        limit_violations: model.robot.limit_violations(q, LIMIT_TOLERANCE),
    })
}

/// The statics' contacts of crawl contact points on a flat floor (normal +z), into `out`.
pub fn floor_contacts(points: &[ContactPoint], out: &mut Vec<Contact>) {
    out.clear();
    let up = Unit::new_unchecked(Vector3::z());
    out.extend(points.iter().map(|c| Contact {
        name: c.name.clone(),
        body: c.body,
        point: c.world,
        normal: up,
    }));
}

/// The planar joint values `[ankle, knee, hip, shoulder]` of one side of the crawl model among
/// `names`/`values` (a table's angle columns): the right side if all four are there, else the
/// left. `None` when neither side is complete.
pub fn planar_joint_angles(
    model: &CrawlModel,
    names: &[String],
    values: &[f64],
) -> Option<[f64; 4]> {
    let find = |joint: usize| {
        let name = &model.robot.joints()[joint].name;
        names.iter().position(|n| n == name).map(|i| values[i])
    };
    for side in [1, 0] {
        let mut out = [0.0; 4];
        let mut complete = true;
        for (i, slot) in out.iter_mut().enumerate() {
            match find(model.joints.planar[i][side]) {
                Some(v) => *slot = v,
                None => complete = false,
            }
        }
        if complete {
            return Some(out);
        }
    }
    None
}

/// Whether `names` holds all four planar joints of one side (see [`planar_joint_angles`]).
pub fn has_planar_joints(model: &CrawlModel, names: &[String]) -> bool {
    let zeros = vec![0.0; names.len()];
    planar_joint_angles(model, names, &zeros).is_some()
}
