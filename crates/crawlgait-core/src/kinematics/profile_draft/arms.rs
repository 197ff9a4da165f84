//! The draft's arms: the chains from the trunk that are not legs, their joints' roles by axis and geometry, the forearm and its contact points, the spacing and the arm method.

use super::*;

impl Drafter<'_> {
    /// The two arms (left first) and the trunk body they branch from.
    pub(super) fn arms(
        &mut self,
        legs: &[Leg; 2],
        leg_joints: &BTreeSet<usize>,
    ) -> Result<([Arm; 2], usize)> {
        let robot = self.robot;
        let hip_z = legs
            .iter()
            .map(|l| self.ws.joint_origins[l.pitch[0]].z)
            .fold(f64::NEG_INFINITY, f64::max);
        let hand_on = |sign: f64| -> Option<usize> {
            (0..robot.bodies().len())
                .filter(|&b| {
                    self.is_leaf(b)
                        && legs.iter().all(|l| l.foot != b)
                        && sign * self.body_origin(b).y > 0.01
                        && robot
                            .supporting_joints(b)
                            .iter()
                            .all(|j| !leg_joints.contains(j))
                })
                .max_by_key(|&b| (robot.supporting_joints(b).len(), std::cmp::Reverse(b)))
        };
        let mut hands = [0; 2];
        for (side, sign) in [(0, 1.0), (1, -1.0)] {
            hands[side] = hand_on(sign).ok_or_else(|| {
                self.missing(format!(
                    "no {} arm: no leaf of the tree off the legs lies on that side (more than \
                     1 cm from y = 0)",
                    ["left", "right"][side]
                ))
            })?;
        }
        let paths = hands.map(|h| robot.supporting_joints(h));
        let shared = paths[0]
            .iter()
            .zip(paths[1])
            .take_while(|(a, b)| a == b)
            .count();
        let own = [&paths[0][shared..], &paths[1][shared..]];
        let trunk = own[0]
            .first()
            .map(|&j| robot.joints()[j].parent_body)
            .unwrap_or(0);
        let mut arms = Vec::with_capacity(2);
        for side in 0..2 {
            let name = ["left", "right"][side];
            let joints = own[side];
            let hand = self.body_name(hands[side]);
            if joints.len() < 4 {
                return Err(self.missing(format!(
                    "the {name} arm ({} -> {hand}) has {} joints of its own ({}): an arm needs \
                     four, shoulder pitch, shoulder roll, elbow yaw and elbow roll",
                    self.body_name(trunk),
                    joints.len(),
                    self.joint_names(joints)
                )));
            }
            if self.ws.joint_origins[joints[0]].z <= hip_z {
                return Err(self.missing(format!(
                    "no {name} arm: the chain {} -> {hand} branches off below the hips",
                    self.body_name(trunk)
                )));
            }
            arms.push(self.arm(name, joints, hand)?);
        }
        let [left, right]: [Arm; 2] = arms
            .try_into()
            .map_err(|_| self.missing("two arms".into()))?;
        self.check_planar_axis("shoulder pitch", left.shoulder_pitch);
        self.check_mirrored("shoulder pitch", left.shoulder_pitch, right.shoulder_pitch);
        Ok(([left, right], trunk))
    }

    /// One arm from its own joints (from the trunk to the hand leaf `hand`).
    fn arm(&mut self, side: &str, joints: &[usize], hand: &str) -> Result<Arm> {
        let shoulder_index = joints.iter().take(3).position(|&j| {
            self.turns(j) && degrees_off_y(&self.axis(j)) <= SHOULDER_PITCH_TOLERANCE_DEG
        });
        let shoulder_index = match shoulder_index {
            Some(i) => i,
            None => {
                let described: Vec<String> = joints
                    .iter()
                    .take(3)
                    .map(|&j| format!("{} about {}", self.joint_name(j), fmt_vector(&self.axis(j))))
                    .collect();
                self.findings.push(format!(
                    "{side} arm: no joint of the shoulder turns about y ({}): drafted {} as the \
                     shoulder pitch for you to replace; the crawl model needs a shoulder pitch \
                     joint about y and will refuse this one",
                    described.join(", "),
                    self.joint_name(joints[0])
                ));
                0
            }
        };
        let shoulder_pitch = joints[shoulder_index];
        let rest = &joints[shoulder_index + 1..];
        if rest.len() < 3 {
            return Err(self.missing(format!(
                "the {side} arm (-> {hand}) has {} joints after its shoulder pitch {} ({}): it \
                 needs three, shoulder roll, elbow yaw and elbow roll",
                rest.len(),
                self.joint_name(shoulder_pitch),
                self.joint_names(rest)
            )));
        }
        let shoulder = self.origin(shoulder_pitch);
        // The elbow roll: the last of the next three away from the shoulder that turns across
        // its forearm.
        let mut elbow_choice = None;
        for i in (0..3).rev() {
            let j = rest[i];
            if (self.origin(j) - shoulder).norm() <= SAME_PLACE_M || !self.turns(j) {
                continue;
            }
            let forearm = self.forearm(side, &rest[i..])?;
            if degrees_between_lines(&self.axis(j), &forearm.direction)
                >= 90.0 - PITCH_TOLERANCE_DEG
            {
                elbow_choice = Some((i, forearm));
                break;
            }
        }
        let (elbow_index, forearm) = match elbow_choice {
            Some(choice) => choice,
            None => {
                self.findings.push(format!(
                    "{side} arm: none of {} bends the forearm against the upper arm: drafted {} \
                     as the elbow roll",
                    self.joint_names(&rest[..3]),
                    self.joint_name(rest[2])
                ));
                (2, self.forearm(side, &rest[2..])?)
            }
        };
        let elbow_roll = rest[elbow_index];
        let others: Vec<usize> = (0..3)
            .filter(|&i| i != elbow_index)
            .map(|i| rest[i])
            .collect();
        let upper_arm = forearm.elbow - shoulder;
        let along = |j: usize| degrees_between_lines(&self.axis(j), &upper_arm);
        let (elbow_yaw, shoulder_roll) = if along(others[1]) < along(others[0]) {
            (others[1], others[0])
        } else {
            (others[0], others[1])
        };
        if along(elbow_yaw) > PITCH_TOLERANCE_DEG {
            self.findings.push(format!(
                "{side} arm: {} plays the elbow yaw but its axis is {:.1} deg off the upper arm",
                self.joint_name(elbow_yaw),
                along(elbow_yaw)
            ));
        }
        let wrist_yaw = forearm.joints.iter().copied().find(|&j| {
            self.turns(j)
                && degrees_between_lines(&self.axis(j), &forearm.direction) <= PITCH_TOLERANCE_DEG
        });
        let radius = self.forearm_radius(side, elbow_roll, &forearm)?;
        self.findings.push(format!(
            "{side} arm: {} -> {hand}: shoulder pitch {}, shoulder roll {}, elbow yaw {}, elbow \
             roll (bends the elbow) {}, wrist yaw {}; forearm {:.4} m from the elbow {} the \
             wrist, radius {:.4} m",
            self.body_name(self.robot.joints()[joints[0]].parent_body),
            self.joint_name(shoulder_pitch),
            self.joint_name(shoulder_roll),
            self.joint_name(elbow_yaw),
            self.joint_name(elbow_roll),
            wrist_yaw.map_or("none (no joint turns about the forearm)", |j| self
                .joint_name(j)),
            (forearm.wrist - forearm.elbow).norm(),
            if forearm.to_joint {
                "to the joint at"
            } else {
                "to the far end of its collision shapes at"
            },
            radius
        ));
        Ok(Arm {
            shoulder_pitch,
            shoulder_roll,
            elbow_yaw,
            elbow_roll,
            wrist_yaw,
            elbow: forearm.elbow,
            wrist: forearm.wrist,
            radius,
            forearm_body: self.robot.joints()[elbow_roll].child_body,
        })
    }

    /// The forearm beyond the elbow joint `chain[0]` (`chain`: it and the arm's later joints).
    fn forearm(&self, side: &str, chain: &[usize]) -> Result<Forearm> {
        let elbow = self.origin(chain[0]);
        let far = chain[1..]
            .iter()
            .position(|&j| (self.origin(j) - elbow).norm() > FOREARM_MIN_LENGTH_M)
            .map(|i| i + 1);
        if let Some(far) = far {
            let wrist = self.origin(chain[far]);
            let at_wrist = chain[far..]
                .iter()
                .take_while(|&&j| (self.origin(j) - wrist).norm() <= SAME_PLACE_M)
                .count();
            return Ok(Forearm {
                elbow,
                wrist,
                direction: (wrist - elbow).normalize(),
                joints: chain[1..far + at_wrist].to_vec(),
                bodies: chain[..far]
                    .iter()
                    .map(|&j| self.robot.joints()[j].child_body)
                    .collect(),
                to_joint: true,
            });
        }
        let bodies: Vec<usize> = chain
            .iter()
            .map(|&j| self.robot.joints()[j].child_body)
            .collect();
        let shapes = self.shapes(&bodies, true);
        let Some(largest) = shapes
            .iter()
            .max_by(|a, b| a.volume().total_cmp(&b.volume()))
        else {
            return Err(self.missing(format!(
                "the {side} forearm (link {}) has neither a joint beyond the elbow {} nor a \
                 collision shape: nothing tells where it ends (load the robot with \
                 --shapes-from-inertia, or add a <collision> shape)",
                self.body_name(bodies[0]),
                self.joint_name(chain[0])
            )));
        };
        let centre = self.bounds(&shapes).centre() - elbow;
        let direction = if centre.norm() > SAME_PLACE_M {
            centre.normalize()
        } else {
            let axis = largest
                .long_axis()
                .map(|a| self.draft(a))
                .unwrap_or_else(Vector3::x);
            if axis.x < 0.0 { -axis } else { axis }
        };
        let world_direction = self.draft(direction);
        let reach = support(&shapes, &world_direction) - self.draft(elbow).dot(&world_direction);
        Ok(Forearm {
            elbow,
            wrist: elbow + reach * direction,
            direction,
            joints: chain[1..].to_vec(),
            bodies,
            to_joint: false,
        })
    }

    /// The forearm's radius about its axis: the thinnest extent of its shapes around the axis.
    fn forearm_radius(&self, side: &str, elbow_roll: usize, forearm: &Forearm) -> Result<f64> {
        let shapes = self.shapes(&forearm.bodies, true);
        if shapes.is_empty() {
            return Err(self.missing(format!(
                "the {side} forearm (link {}, after {}) has no collision shape to measure its \
                 radius on (load the robot with --shapes-from-inertia, or add a <collision> \
                 shape)",
                self.body_name(forearm.bodies[0]),
                self.joint_name(elbow_roll)
            )));
        }
        let d = self.draft(forearm.direction);
        let helper = if d.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::z()
        };
        let e1 = d.cross(&helper).normalize();
        let e2 = d.cross(&e1);
        let elbow = self.draft(forearm.elbow);
        let radius = (0..16)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / 16.0;
                let u = t.cos() * e1 + t.sin() * e2;
                support(&shapes, &u) - elbow.dot(&u)
            })
            .fold(f64::INFINITY, f64::min);
        Ok(round(radius.max(0.0)))
    }

    /// d_f: [`FOREARM_SPACING_RATIO`] times the shoulders' distance, at most the shoulders'
    /// distance plus 1.8 upper arms (so that the elbows need not point straight sideways).
    pub(super) fn forearm_spacing(&mut self, arms: &[Arm; 2]) -> f64 {
        let shoulders = [0, 1].map(|s| self.origin(arms[s].shoulder_pitch));
        let d_s = (shoulders[0].y - shoulders[1].y).abs();
        let upper_arm = (arms[0].elbow - shoulders[0]).norm();
        let wanted = FOREARM_SPACING_RATIO * d_s;
        let cap = d_s + 2.0 * 0.9 * upper_arm;
        let spacing = (wanted.min(cap) * 1e4).round() / 1e4;
        self.findings.push(format!(
            "forearm spacing {spacing:.4} m: {FOREARM_SPACING_RATIO:.3} x the shoulders' {d_s:.4} m \
             (the Nao's ratio){}",
            if wanted > cap {
                format!(", limited by the upper arm ({upper_arm:.4} m)")
            } else {
                String::new()
            }
        ));
        spacing
    }

    /// `nao` when the crawl model's closed form accepts both arms, else `numerical`.
    pub(super) fn arm_method(&mut self, arms: &[Arm; 2], forearms: &[Vec<String>]) -> ArmMethod {
        for arm in arms {
            let tilt = self.ws.joint_axes[arm.shoulder_pitch]
                .y
                .abs()
                .clamp(0.0, 1.0)
                .acos();
            if tilt > 1e-3 {
                self.findings.push(format!(
                    "arm method numerical: the shoulder pitch {} is tilted {:.1} deg out of the \
                     sagittal plane's normal; the numerical arm solves it with the other arm \
                     joints on the 3-D model (the closed form needs it along y)",
                    self.joint_name(arm.shoulder_pitch),
                    tilt.to_degrees()
                ));
                return ArmMethod::Numerical;
            }
        }
        for (arm, frames) in arms.iter().zip(forearms) {
            let elbow = self.frame_world(&frames[0]);
            let wrist = self.frame_world(&frames[1]);
            if let Some((j, what)) = closed_form_arm_problem(
                self.robot,
                &self.ws,
                [arm.shoulder_roll, arm.elbow_yaw, arm.elbow_roll],
                elbow,
                Some(wrist),
            ) {
                self.findings.push(format!(
                    "arm method numerical: joint {} {what}, so the closed form for arms built \
                     like the Nao's does not apply",
                    self.joint_name(j)
                ));
                return ArmMethod::Numerical;
            }
        }
        self.findings
            .push("arm method nao: both arms are built like the Nao's (closed form)".into());
        ArmMethod::Nao
    }
}

/// A forearm as found (draft frame).
pub(super) struct Forearm {
    elbow: Vector3<f64>,
    wrist: Vector3<f64>,
    /// Unit, from the elbow to the wrist.
    direction: Vector3<f64>,
    /// The joints after the elbow up to those at the wrist (the wrist yaw's candidates).
    joints: Vec<usize>,
    /// The bodies of the forearm (the elbow's child up to the wrist).
    bodies: Vec<usize>,
    /// Whether the wrist is a joint (else the far end of the shapes).
    to_joint: bool,
}
