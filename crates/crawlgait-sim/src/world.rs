//! The robot in the engine: one rapier multibody (reduced coordinates, so the joints hold
//! exactly) with a free root, built from the project's own [`RobotModel`], on a floor.
//!
//! * Bodies: every model body (URDF links welded by fixed joints) is a dynamic rigid body with
//!   the model's mass, centre of mass and inertia tensor. A body with no mass stays massless;
//!   the engine is never given a default mass.
//! * Shapes: the model's primitive collision shapes (boxes, spheres, cylinders along their
//!   local z as in URDF), with no density of their own, the settings' friction and restitution.
//! * Joints: revolute multibody joints on the URDF axes, zero angle at the URDF zero, with the
//!   URDF position limits as engine limits; a mimic joint is coupled to its leader
//!   (`q = multiplier * q_leader + offset`) by the engine's dof coupling, so one motor drives
//!   both, as on the Nao's HipYawPitch. The engine's default joint damping is removed: all
//!   damping comes from the servos.
//! * Self-collision: between every two bodies except those joined by a joint and those whose
//!   shapes already overlap in the neutral pose or in the starting pose (as a robot's
//!   "adjacent" and "always in collision" pairs are disabled); [`RobotWorld::excluded_pairs`]
//!   lists them.
//! * The floor: a half-space z <= 0. Gravity along -z. Sleeping is disabled. Friction acts in
//!   the position correction too ([`crate::SimSettings::friction_in_position_correction`]).

use std::collections::{HashMap, HashSet};

use crawlgait_core::kinematics::forward::forward_kinematics;
use crawlgait_core::model::{JointKind, RobotModel, Shape, Workspace};
use nalgebra::IsometryMatrix3;
use rapier3d_f64::parry::query;
use rapier3d_f64::prelude::*;

use crate::convert::{to_isometry, to_pose, to_vector};
use crate::error::{Result, SimError};
use crate::servo::ServoCommand;
use crate::settings::SimSettings;

/// Lets every contact through except the excluded pairs of robot bodies.
pub(crate) struct ContactFilter {
    collider_body: HashMap<ColliderHandle, usize>,
    excluded: HashSet<(usize, usize)>,
}

impl PhysicsHooks for ContactFilter {
    fn filter_contact_pair(&self, context: &PairFilterContext) -> Option<SolverFlags> {
        let a = self.collider_body.get(&context.collider1);
        let b = self.collider_body.get(&context.collider2);
        match (a, b) {
            (Some(&a), Some(&b)) if self.excluded.contains(&(a.min(b), a.max(b))) => None,
            _ => Some(SolverFlags::COMPUTE_RIGID_IMPULSES),
        }
    }
}

/// The robot on the floor in a rapier world.
pub struct RobotWorld<'m> {
    pub(crate) model: &'m RobotModel,
    pub(crate) world: PhysicsWorld,
    pub(crate) hooks: ContactFilter,
    /// Rigid body of each model body.
    pub(crate) bodies: Vec<RigidBodyHandle>,
    /// Multibody link id of each model body (multibody articulation).
    pub(crate) links: Vec<usize>,
    pub(crate) multibody: MultibodyIndex,
    pub(crate) floor: ColliderHandle,
    pub(crate) time_s: f64,
}

/// The rotation taking the engine joint frame's x axis onto `axis`.
fn x_to_axis(axis: &nalgebra::Vector3<f64>) -> Rotation {
    Rotation::from_rotation_arc(Vector::X, to_vector(axis).normalize())
}

fn collider_for(shape: &Shape) -> ColliderBuilder {
    match *shape {
        Shape::Box { half_extents: h } => ColliderBuilder::cuboid(h[0], h[1], h[2]),
        Shape::Sphere { radius } => ColliderBuilder::ball(radius),
        Shape::Cylinder { radius, length } => ColliderBuilder::cylinder(0.5 * length, radius),
    }
}

/// The shape's pose in its body: URDF cylinders lie along z, the engine's along y.
fn shape_pose(shape: &Shape, placement: &IsometryMatrix3<f64>) -> Pose {
    let pose = to_pose(placement);
    match shape {
        Shape::Cylinder { .. } => {
            pose * Pose::from_rotation(Rotation::from_rotation_x(std::f64::consts::FRAC_PI_2))
        }
        _ => pose,
    }
}

impl<'m> RobotWorld<'m> {
    /// Builds the world with the robot at joint positions `q` (model order, mimic joints
    /// enforced here) and its root body at `base`, at rest.
    pub fn new(
        model: &'m RobotModel,
        settings: &SimSettings,
        q: &[f64],
        base: &IsometryMatrix3<f64>,
    ) -> Result<Self> {
        settings.validate()?;
        model.check_configuration(q)?;
        model.require_valid_inertia("the physics simulation")?;
        let robot = || model.name().to_string();
        if model.collisions().is_empty() {
            return Err(SimError::Model {
                robot: robot(),
                what: "it has no collision shapes: nothing can touch the floor".into(),
            });
        }
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -settings.gravity_m_s2);
        world.integration_parameters.dt = settings.time_step_s;
        world.integration_parameters.num_solver_iterations = settings.solver_iterations;
        world.integration_parameters.friction_in_bias_pass =
            settings.friction_in_position_correction;

        let floor_body = world.insert_body(RigidBodyBuilder::fixed());
        let floor = world.insert_collider(
            ColliderBuilder::halfspace(nalgebra::Unit::new_unchecked(Vector::Z))
                .friction(settings.friction)
                .restitution(settings.restitution),
            Some(floor_body),
        );

        let mut q = q.to_vec();
        model.enforce_mimic(&mut q);
        let mut ws = Workspace::new(model);
        forward_kinematics(model, &mut ws, base, &q);

        let mut bodies = Vec::with_capacity(model.bodies().len());
        for (b, body) in model.bodies().iter().enumerate() {
            let c = body.center_of_mass;
            let i = body.inertia;
            let inertia = Matrix::from_cols_array(&[
                i[(0, 0)],
                i[(1, 0)],
                i[(2, 0)],
                i[(0, 1)],
                i[(1, 1)],
                i[(2, 1)],
                i[(0, 2)],
                i[(1, 2)],
                i[(2, 2)],
            ]);
            let props =
                MassProperties::with_inertia_matrix(Vector::new(c.x, c.y, c.z), body.mass, inertia);
            let handle = world.insert_body(
                RigidBodyBuilder::dynamic()
                    .pose(to_pose(&ws.body_placements[b]))
                    .additional_mass_properties(props)
                    .can_sleep(false),
            );
            bodies.push(handle);
        }

        let mut collider_body = HashMap::new();
        for collision in model.collisions() {
            let handle = world.insert_collider(
                collider_for(&collision.shape)
                    .position(shape_pose(&collision.shape, &collision.placement))
                    .density(0.0)
                    .friction(settings.friction)
                    .restitution(settings.restitution)
                    .active_hooks(ActiveHooks::FILTER_CONTACT_PAIRS),
                Some(bodies[collision.body]),
            );
            collider_body.insert(handle, collision.body);
        }

        for joint in model.joints() {
            if joint.kind == JointKind::Prismatic {
                return Err(SimError::Model {
                    robot: robot(),
                    what: format!(
                        "joint '{}' is prismatic: not supported by the simulator",
                        joint.name
                    ),
                });
            }
            let rot = x_to_axis(&joint.axis.into_inner());
            let frame1 = to_pose(&joint.origin) * Pose::from_rotation(rot);
            let frame2 = Pose::from_rotation(rot);
            let mut builder = GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
                .local_frame1(frame1)
                .local_frame2(frame2)
                .contacts_enabled(false);
            if joint.kind == JointKind::Revolute {
                builder = builder.limits(JointAxis::AngX, [joint.limits.lower, joint.limits.upper]);
            }
            world
                .multibody_joints
                .insert(
                    bodies[joint.parent_body],
                    bodies[joint.child_body],
                    builder.build(),
                    true,
                )
                .ok_or_else(|| SimError::Model {
                    robot: robot(),
                    what: format!("joint '{}' closes a loop", joint.name),
                })?;
        }

        let mut links = Vec::with_capacity(bodies.len());
        let mut multibody = None;
        for &h in &bodies {
            let link = world
                .multibody_joints
                .rigid_body_link(h)
                .copied()
                .ok_or_else(|| SimError::Model {
                    robot: robot(),
                    what: "a body is not part of the robot's multibody".into(),
                })?;
            multibody = Some(link.multibody);
            links.push(link.id);
        }
        let multibody = multibody.ok_or_else(|| SimError::Model {
            robot: robot(),
            what: "it has no bodies".into(),
        })?;

        let excluded = excluded_pairs(model, &q, base);
        let mut robot_world = Self {
            model,
            world,
            hooks: ContactFilter {
                collider_body,
                excluded,
            },
            bodies,
            links,
            multibody,
            floor,
            time_s: 0.0,
        };
        check_masses(model, settings)?;
        robot_world.configure_multibody(settings);
        robot_world.set_state(&q, base)?;
        Ok(robot_world)
    }

    /// Damping, armature and mimic couplings of the multibody.
    fn configure_multibody(&mut self, settings: &SimSettings) {
        let model = self.model;
        let links = self.links.clone();
        let mb = self.multibody_mut();
        mb.damping_mut().fill(0.0);
        for joint in model.joints() {
            let link = mb.link(links[joint.child_body]).map(|l| l.assembly_id());
            if let Some(dof) = link {
                mb.armature_mut()[dof] = settings.servo.armature_kg_m2;
            }
        }
        for joint in model.joints() {
            if let Some(m) = joint.mimic {
                let leader = model.joints()[m.leader].child_body;
                mb.add_dof_coupling(MultibodyDofCoupling {
                    link1: links[leader],
                    dof1: 0,
                    axis1: 3,
                    link2: links[joint.child_body],
                    dof2: 0,
                    axis2: 3,
                    coeff: m.multiplier,
                    offset: m.offset,
                });
            }
        }
    }

    pub(crate) fn multibody_mut(&mut self) -> &mut Multibody {
        let index = self.multibody;
        self.world
            .multibody_joints
            .get_multibody_mut(index)
            .expect("the robot's multibody exists for the world's lifetime")
    }

    pub(crate) fn multibody(&self) -> &Multibody {
        let index = self.multibody;
        self.world
            .multibody_joints
            .get_multibody(index)
            .expect("the robot's multibody exists for the world's lifetime")
    }

    /// Puts the robot at joint positions `q` (mimic joints enforced) with its root at `base`,
    /// every velocity zero.
    pub fn set_state(&mut self, q: &[f64], base: &IsometryMatrix3<f64>) -> Result<()> {
        self.model.check_configuration(q)?;
        let mut q = q.to_vec();
        self.model.enforce_mimic(&mut q);
        self.set_multibody_state(&q, base);
        for &h in &self.bodies {
            let rb = &mut self.world.bodies[h];
            rb.set_linvel(Vector::ZERO, true);
            rb.set_angvel(Vector::ZERO, true);
        }
        Ok(())
    }

    fn set_multibody_state(&mut self, q: &[f64], base: &IsometryMatrix3<f64>) {
        let model = self.model;
        let links = self.links.clone();
        let mb = self.multibody_mut();
        // Displacements from the current coordinates to the target ones.
        let mut disp = vec![0.0; mb.ndofs()];
        let current_root = mb.root().joint().body_to_parent();
        let target_root = to_pose(base);
        let dt = target_root.translation - current_root.translation;
        let scaled = (target_root.rotation * current_root.rotation.inverse()).to_scaled_axis();
        disp[..6].copy_from_slice(&[dt.x, dt.y, dt.z, scaled.x, scaled.y, scaled.z]);
        for (j, joint) in model.joints().iter().enumerate() {
            if let Some(link) = mb.link(links[joint.child_body]) {
                disp[link.assembly_id()] = q[j] - link.joint().coords()[3];
            }
        }
        mb.apply_displacements(&disp);
        mb.generalized_velocity_mut().fill(0.0);
        let index = self.multibody;
        let world = &mut self.world;
        if let Some(mb) = world.multibody_joints.get_multibody_mut(index) {
            mb.forward_kinematics(&world.bodies, false);
            mb.update_rigid_bodies(&mut world.bodies, true);
        }
    }

    /// The model this world plays.
    pub fn model(&self) -> &RobotModel {
        self.model
    }

    /// Simulated time since the world was built (s).
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Joint positions (rad), model order.
    pub fn joint_positions(&self, out: &mut [f64]) {
        let mb = self.multibody();
        for (j, joint) in self.model.joints().iter().enumerate() {
            out[j] = mb
                .link(self.links[joint.child_body])
                .map_or(f64::NAN, |l| l.joint().coords()[3]);
        }
    }

    /// Joint velocities (rad/s), model order.
    pub fn joint_velocities(&self, out: &mut [f64]) {
        let mb = self.multibody();
        let v = mb.generalized_velocity();
        for (j, joint) in self.model.joints().iter().enumerate() {
            out[j] = mb
                .link(self.links[joint.child_body])
                .map_or(f64::NAN, |l| v[l.assembly_id()]);
        }
    }

    /// World placement of model body `b`.
    pub fn body_placement(&self, b: usize) -> IsometryMatrix3<f64> {
        to_isometry(self.world.bodies[self.bodies[b]].position())
    }

    /// Linear velocity (m/s) of a point fixed to model body `b`, given in world coordinates.
    pub fn point_velocity(
        &self,
        b: usize,
        point: &nalgebra::Point3<f64>,
    ) -> nalgebra::Vector3<f64> {
        let rb = &self.world.bodies[self.bodies[b]];
        let v = rb.velocity_at_point(Vector::new(point.x, point.y, point.z));
        nalgebra::Vector3::new(v.x, v.y, v.z)
    }

    /// Sets every motor's command (model order) for the next step: implicit springs and
    /// dampers in the engine's joints, and explicit torques as a pair of equal and opposite
    /// torques about the joint's world axis on its child and parent bodies (exactly a
    /// generalized force on that joint and nothing else).
    pub fn set_servo_commands(&mut self, commands: &[ServoCommand]) {
        let mut explicit = vec![0.0; commands.len()];
        let links = self.links.clone();
        let model = self.model;
        let mb = self.multibody_mut();
        for (j, joint) in model.joints().iter().enumerate() {
            let Some(link) = mb.link_mut(links[joint.child_body]) else {
                continue;
            };
            let dof = link.assembly_id();
            let (stiffness, rest, damping) = match commands[j] {
                ServoCommand::Off => (0.0, 0.0, 0.0),
                ServoCommand::Implicit {
                    kp,
                    kd,
                    target_rad,
                    feed_forward_nm,
                } => {
                    explicit[j] = feed_forward_nm;
                    (kp, target_rad, kd)
                }
                ServoCommand::Saturated { torque_nm } => {
                    explicit[j] = torque_nm;
                    (0.0, 0.0, 0.0)
                }
            };
            link.joint.set_spring(3, stiffness, rest);
            mb.damping_mut()[dof] = damping;
        }
        self.set_joint_torques(&explicit);
    }

    /// Sets an explicit motor torque on every joint (N m, model order) for the next step, as
    /// [`RobotWorld::set_servo_commands`] applies them; the implicit springs and dampers it set
    /// stay until the next servo commands.
    pub fn set_joint_torques(&mut self, tau: &[f64]) {
        for &h in &self.bodies {
            self.world.bodies[h].reset_torques(false);
        }
        for (j, joint) in self.model.joints().iter().enumerate() {
            if tau[j] == 0.0 {
                continue;
            }
            let child = self.bodies[joint.child_body];
            let rot = self.world.bodies[child].position().rotation;
            let axis = rot * to_vector(&joint.axis.into_inner());
            let torque = axis * tau[j];
            self.world.bodies[child].add_torque(torque, false);
            self.world.bodies[self.bodies[joint.parent_body]].add_torque(-torque, false);
        }
    }

    /// The time step (s).
    pub fn time_step_s(&self) -> f64 {
        self.world.integration_parameters.dt
    }

    /// Advances one time step; a non-finite state is an error naming the body.
    pub fn step(&mut self) -> Result<()> {
        self.world.step_with_events(&self.hooks, &());
        self.time_s += self.world.integration_parameters.dt;
        for (b, &h) in self.bodies.iter().enumerate() {
            let rb = &self.world.bodies[h];
            let p = rb.position();
            let what = if !(p.translation.is_finite() && p.rotation.is_finite()) {
                Some("position")
            } else if !(rb.linvel().is_finite() && rb.angvel().is_finite()) {
                Some("velocity")
            } else {
                None
            };
            if let Some(what) = what {
                return Err(SimError::BlowUp {
                    time_s: self.time_s,
                    body: self.model.bodies()[b].name.clone(),
                    what,
                });
            }
        }
        Ok(())
    }

    /// Per model body, the normal force (N) the floor exerts on it in the last step.
    pub fn floor_normal_forces(&self, out: &mut [f64]) {
        out.fill(0.0);
        let dt = self.world.integration_parameters.dt;
        for pair in self.world.narrow_phase.contact_pairs_with(self.floor) {
            let other = if pair.collider1 == self.floor {
                pair.collider2
            } else {
                pair.collider1
            };
            if let Some(&b) = self.hooks.collider_body.get(&other) {
                out[b] += pair.total_impulse().z.abs() / dt;
            }
        }
    }

    /// The excluded self-collision pairs, as URDF link names.
    pub fn excluded_pairs(&self) -> Vec<(String, String)> {
        let mut pairs: Vec<_> = self.hooks.excluded.iter().copied().collect();
        pairs.sort_unstable();
        pairs
            .into_iter()
            .map(|(a, b)| {
                (
                    self.model.bodies()[a].name.clone(),
                    self.model.bodies()[b].name.clone(),
                )
            })
            .collect()
    }
}

/// Body pairs that never collide: joined by a joint, or overlapping in the neutral pose or at
/// `q`.
fn excluded_pairs(
    model: &RobotModel,
    q: &[f64],
    base: &IsometryMatrix3<f64>,
) -> HashSet<(usize, usize)> {
    let mut excluded = HashSet::new();
    for joint in model.joints() {
        let (a, b) = (joint.parent_body, joint.child_body);
        excluded.insert((a.min(b), a.max(b)));
    }
    let mut ws = Workspace::new(model);
    let neutral = model.neutral_configuration();
    for (config, root) in [(&neutral[..], &IsometryMatrix3::identity()), (q, base)] {
        forward_kinematics(model, &mut ws, root, config);
        let placed: Vec<(usize, Pose, SharedShape)> = model
            .collisions()
            .iter()
            .map(|c| {
                let world =
                    to_pose(&ws.body_placements[c.body]) * shape_pose(&c.shape, &c.placement);
                let shape = collider_for(&c.shape).shape;
                (c.body, world, shape)
            })
            .collect();
        for (i, (a, pa, sa)) in placed.iter().enumerate() {
            for (b, pb, sb) in &placed[i + 1..] {
                if a == b {
                    continue;
                }
                let pair = ((*a).min(*b), (*a).max(*b));
                if excluded.contains(&pair) {
                    continue;
                }
                if query::intersection_test(pa, sa.as_ref(), pb, sb.as_ref())
                    .map_or(true, |i| i.intersecting)
                {
                    excluded.insert(pair);
                }
            }
        }
    }
    excluded
}

/// Every joint must move some mass, or the engine's equations are singular.
fn check_masses(model: &RobotModel, settings: &SimSettings) -> Result<()> {
    for (j, joint) in model.joints().iter().enumerate() {
        let subtree_mass: f64 = model
            .bodies()
            .iter()
            .enumerate()
            .filter(|(b, _)| model.supporting_joints(*b).contains(&j))
            .map(|(_, body)| body.mass)
            .sum();
        if subtree_mass <= 0.0 && settings.servo.armature_kg_m2 <= 0.0 {
            return Err(SimError::Model {
                robot: model.name().to_string(),
                what: format!(
                    "joint '{}' moves no mass (its links have no <inertial>): give its links \
                     their inertia or set servo.armature_kg_m2 (`--armature` on the command \
                     line)",
                    joint.name
                ),
            });
        }
    }
    Ok(())
}
