//! The draft's legs: the feet found as leaves of the tree, their chains to the trunk, the pitch joints by their axes, and the mirror and planarity checks.

use super::*;

impl Drafter<'_> {
    /// The two feet and their legs' pitch joints, left first; sets the heading.
    pub(super) fn legs(&mut self) -> Result<[Leg; 2]> {
        let robot = self.robot;
        let mut leaves: Vec<(usize, f64)> = (0..robot.bodies().len())
            .filter(|&b| self.is_leaf(b))
            .map(|b| (b, self.lowest_z(b)))
            .collect();
        leaves.sort_by(|a, b| a.1.total_cmp(&b.1));
        let lowest_on = |sign: f64| {
            leaves
                .iter()
                .find(|(b, _)| sign * self.ws.body_placements[*b].translation.vector.y > 0.01)
                .map(|&(b, _)| b)
        };
        let (Some(a), Some(b)) = (lowest_on(1.0), lowest_on(-1.0)) else {
            let listed: Vec<String> = leaves
                .iter()
                .take(4)
                .map(|&(b, z)| {
                    let p = self.ws.body_placements[b].translation.vector;
                    format!(
                        "{} (lowest z {z:.3} m, origin y {:.3} m)",
                        self.body_name(b),
                        p.y
                    )
                })
                .collect();
            return Err(self.missing(format!(
                "no two feet: the feet are the lowest leaves of the tree on either side of y = 0 \
                 (more than 1 cm off it), and the lowest leaves of the tree are {}",
                if listed.is_empty() {
                    "none (the robot has no moving joints)".to_string()
                } else {
                    listed.join(", ")
                }
            )));
        };
        let mut legs = [self.leg(a, "leg on +y")?, self.leg(b, "leg on -y")?];
        // Which way is forward: a knee bends the shin backward within its limits; when its
        // range does not tell (symmetric or unlimited), the foot reaches further forward than
        // back from the ankle.
        let behind: Vec<bool> = legs.iter().map(|leg| self.points_backward(leg)).collect();
        if behind.iter().all(|&b| b) {
            self.heading = -1.0;
            legs.swap(0, 1);
            self.findings.push(format!(
                "the knees bend and the toes point along -x: the root frame ({}) is turned half a turn about \
                 z from REP 103's x forward, y left; drafted with -x forward and -y left (left \
                 foot {}), but the crawl model reads x as forward: turn the root frame in the \
                 URDF before using this profile",
                self.body_name(0),
                self.body_name(legs[0].foot)
            ));
        }
        for (side, leg) in ["left", "right"].iter().zip(&legs) {
            let path = robot.supporting_joints(leg.foot);
            self.findings.push(format!(
                "{side} leg: {} -> {} ({}), pitch joints: hip {}, knee {}, ankle {}",
                self.body_name(0),
                self.body_name(leg.foot),
                self.joint_names(path),
                self.joint_name(leg.pitch[0]),
                self.joint_name(leg.pitch[1]),
                self.joint_name(leg.pitch[2])
            ));
        }
        for (role, i) in [("hip", 0), ("knee", 1), ("ankle", 2)] {
            let [l, r] = [legs[0].pitch[i], legs[1].pitch[i]];
            self.check_planar_axis(&format!("{role} pitch"), l);
            self.check_mirrored(role, l, r);
        }
        Ok(legs)
    }

    /// Whether the leg's forward direction is -x: its knee, flexed within its limits, swings
    /// the shin towards +x; or, for a knee whose range does not tell, its foot's shapes lie
    /// mostly behind the ankle.
    fn points_backward(&self, leg: &Leg) -> bool {
        let knee = &self.robot.joints()[leg.pitch[1]];
        let middle = 0.5 * (knee.limits.lower + knee.limits.upper);
        if middle.is_finite() && middle.abs() > 0.1 {
            // Turning by q > 0 about +y swings a point below the joint towards -x.
            return self.ws.joint_axes[leg.pitch[1]].y * middle < 0.0;
        }
        let shapes = self.shapes(&[leg.foot], true);
        if shapes.is_empty() {
            return false;
        }
        let ankle_x = self.ws.joint_origins[leg.pitch[2]].x;
        let (front, back) = (
            support(&shapes, &Vector3::x()) - ankle_x,
            support(&shapes, &-Vector3::x()) + ankle_x,
        );
        back > front + 0.2 * (front + back)
    }

    /// The leg to `foot`: its pitch joints.
    fn leg(&mut self, foot: usize, side: &str) -> Result<Leg> {
        let path = self.robot.supporting_joints(foot);
        let pitch: Vec<usize> = path
            .iter()
            .copied()
            .filter(|&j| {
                self.turns(j) && degrees_off_y(&self.ws.joint_axes[j]) <= PITCH_TOLERANCE_DEG
            })
            .collect();
        if pitch.len() < 3 {
            let described: Vec<String> = path
                .iter()
                .map(|&j| {
                    format!(
                        "{} about {}",
                        self.joint_name(j),
                        fmt_vector(&self.ws.joint_axes[j])
                    )
                })
                .collect();
            return Err(self.missing(format!(
                "the {side} ({} -> {}) has {} pitch joints (axis within {PITCH_TOLERANCE_DEG} \
                 deg of y) where a leg needs three, hip, knee and ankle; its joints: {}",
                self.body_name(0),
                self.body_name(foot),
                pitch.len(),
                if described.is_empty() {
                    "none".to_string()
                } else {
                    described.join(", ")
                }
            )));
        }
        if pitch.len() > 3 {
            let extra: Vec<usize> = pitch[2..pitch.len() - 1].to_vec();
            self.findings.push(format!(
                "the {side} has {} pitch joints: {} also turn about y and are held at 0 \
                 (the planar model has one hip, knee and ankle)",
                pitch.len(),
                self.joint_names(&extra)
            ));
        }
        Ok(Leg {
            foot,
            pitch: [pitch[0], pitch[1], pitch[pitch.len() - 1]],
        })
    }

    /// A finding when a planar joint's axis is not along y as the crawl model requires.
    pub(super) fn check_planar_axis(&mut self, role: &str, j: usize) {
        let axis = self.ws.joint_axes[j];
        if (axis.y.abs() - 1.0).abs() > 1e-6 {
            let off = degrees_off_y(&axis);
            let verdict = if role == "shoulder pitch" && off <= MAX_SHOULDER_TILT_RAD.to_degrees() {
                "the numerical arm solves a shoulder pitch tilted up to 45 deg on the 3-D model"
            } else {
                "the crawl model requires this joint's axis along y and will refuse this profile"
            };
            self.findings.push(format!(
                "{role} joint {}: its axis {} is {off:.1} deg out of the sagittal plane's normal \
                 (y): {verdict}",
                self.joint_name(j),
                fmt_vector(&axis),
            ));
        }
    }

    /// A finding when a left and right planar joint do not mirror each other.
    pub(super) fn check_mirrored(&mut self, role: &str, l: usize, r: usize) {
        let (a, b) = (self.ws.joint_origins[l], self.ws.joint_origins[r]);
        let gap = Vector3::new(a.x - b.x, a.y + b.y, a.z - b.z).norm();
        if gap > 1e-9 {
            self.findings.push(format!(
                "the {role} joints {} and {} do not mirror each other in the zero pose ({:.2} um \
                 off): the crawl model requires them to",
                self.joint_name(l),
                self.joint_name(r),
                gap * 1e6
            ));
        }
    }
}
