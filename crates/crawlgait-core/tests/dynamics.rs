//! Inverse dynamics (`kinematics::inverse_dynamics`) against independent references: the
//! generalized gravity, the mass matrix from the body Jacobians, finite differences of the
//! kinetic energy and of the bodies' momenta, and the closed-form 2-link planar arm.

mod common;

use approx::assert_relative_eq;
use common::{Lcg, random_configuration};
use crawlgait_core::kinematics::center_of_mass::center_of_mass;
use crawlgait_core::kinematics::forward::forward_kinematics;
use crawlgait_core::kinematics::inverse_dynamics::{
    DynamicsScratch, inverse_dynamics_into, mass_matrix,
};
use crawlgait_core::kinematics::jacobian::point_jacobian;
use crawlgait_core::model::{JointKind, RobotModel, Workspace, nao};
use crawlgait_core::statics::gravity::{default_gravity, generalized_gravity_floating};
use nalgebra::{
    DMatrix, DVector, IsometryMatrix3, Matrix3, Rotation3, Translation3, Unit, Vector3,
};

fn placements(model: &RobotModel, base: &IsometryMatrix3<f64>, q: &[f64]) -> Workspace {
    let mut ws = Workspace::new(model);
    forward_kinematics(model, &mut ws, base, q);
    center_of_mass(model, &mut ws);
    ws
}

fn rnea(
    model: &RobotModel,
    ws: &Workspace,
    v: &[f64],
    a: &[f64],
    g: &Vector3<f64>,
) -> DVector<f64> {
    let mut out = DVector::zeros(6 + model.nq());
    let mut scratch = DynamicsScratch::new(model);
    inverse_dynamics_into(model, ws, v, a, g, &mut scratch, out.as_mut_slice());
    out
}

fn tilted_base() -> IsometryMatrix3<f64> {
    IsometryMatrix3::from_parts(
        Translation3::new(0.3, -0.2, 0.15),
        Rotation3::from_euler_angles(0.3, -1.2, 0.5),
    )
}

fn random_vector(rng: &mut Lcg, n: usize, scale: f64) -> Vec<f64> {
    (0..n).map(|_| rng.uniform(-scale, scale)).collect()
}

#[test]
fn at_rest_it_is_the_generalized_gravity() {
    let model = nao();
    let mut rng = Lcg(3);
    let zero = vec![0.0; 6 + model.nq()];
    for _ in 0..20 {
        let q = random_configuration(&model, &mut rng);
        let ws = placements(&model, &tilted_base(), &q);
        let ours = rnea(&model, &ws, &zero, &zero, &default_gravity());
        let reference = generalized_gravity_floating(&model, &ws, &default_gravity());
        for (a, b) in ours.iter().zip(reference.iter()) {
            assert_relative_eq!(*a, *b, epsilon = 1e-12, max_relative = 1e-12);
        }
    }
}

#[test]
fn its_change_with_acceleration_is_the_jacobian_mass_matrix() {
    let model = nao();
    let mut rng = Lcg(11);
    let n = 6 + model.nq();
    for _ in 0..10 {
        let q = random_configuration(&model, &mut rng);
        let ws = placements(&model, &tilted_base(), &q);
        let m = mass_matrix(&model, &ws);
        assert_relative_eq!(m, m.transpose(), epsilon = 1e-14);
        // Positive definite: a Cholesky factor exists.
        assert!(m.clone().cholesky().is_some());
        // Without gravity and velocity, the inverse dynamics is M a, column by column.
        let zero = vec![0.0; n];
        let mut from_rnea = DMatrix::zeros(n, n);
        for k in 0..n {
            let mut a = vec![0.0; n];
            a[k] = 1.0;
            from_rnea
                .column_mut(k)
                .copy_from(&rnea(&model, &ws, &zero, &a, &Vector3::zeros()));
        }
        assert_relative_eq!(from_rnea, m, epsilon = 1e-12);
        // The base block is the total mass.
        assert_relative_eq!(m[(0, 0)], model.total_mass(), max_relative = 1e-12);
        // Linear in the acceleration, with gravity and velocity alike.
        let v = random_vector(&mut rng, n, 1.0);
        let a = random_vector(&mut rng, n, 5.0);
        let g = default_gravity();
        let full = rnea(&model, &ws, &v, &a, &g);
        let bias = rnea(&model, &ws, &v, &zero, &g);
        let ma = &m * DVector::from_column_slice(&a);
        assert_relative_eq!(full - bias, ma, epsilon = 1e-10);
    }
}

/// The motion `t -> (base, q)` with constant generalized acceleration, the base turning about a
/// fixed axis (so its angular velocity and acceleration are exactly the given ones).
struct Motion {
    base: IsometryMatrix3<f64>,
    q: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    axis: Unit<Vector3<f64>>,
    spin: (f64, f64),
}

impl Motion {
    fn random(model: &RobotModel, rng: &mut Lcg) -> Self {
        let n = 6 + model.nq();
        let q = random_configuration(model, rng);
        let mut v = random_vector(rng, n, 1.0);
        let mut a = random_vector(rng, n, 4.0);
        let axis = Unit::new_normalize(Vector3::new(0.3, -0.8, 0.5));
        let spin = (rng.uniform(-1.0, 1.0), rng.uniform(-3.0, 3.0));
        for k in 0..3 {
            v[3 + k] = axis[k] * spin.0;
            a[3 + k] = axis[k] * spin.1;
        }
        Self {
            base: tilted_base(),
            q,
            v,
            a,
            axis,
            spin,
        }
    }

    fn at(&self, model: &RobotModel, t: f64) -> Workspace {
        let quadratic = |x: f64, v: f64, a: f64| x + v * t + 0.5 * a * t * t;
        let shift = Vector3::from_fn(|k, _| quadratic(0.0, self.v[k], self.a[k]));
        let angle = quadratic(0.0, self.spin.0, self.spin.1);
        let rotation = Rotation3::from_axis_angle(&self.axis, angle) * self.base.rotation;
        let base = IsometryMatrix3::from_parts(
            Translation3::from(self.base.translation.vector + shift),
            rotation,
        );
        let q: Vec<f64> = (0..model.nq())
            .map(|j| quadratic(self.q[j], self.v[6 + j], self.a[6 + j]))
            .collect();
        placements(model, &base, &q)
    }
}

/// A body's world angular velocity at `t` by central differences of its rotation.
fn angular_velocity(model: &RobotModel, m: &Motion, b: usize, t: f64) -> Vector3<f64> {
    let h = 1e-5;
    let r1 = m.at(model, t + h).body_placements[b].rotation;
    let r0 = m.at(model, t - h).body_placements[b].rotation;
    (r1 * r0.inverse()).scaled_axis() / (2.0 * h)
}

fn world_inertia(model: &RobotModel, ws: &Workspace, b: usize) -> Matrix3<f64> {
    let r = ws.body_placements[b].rotation.matrix();
    r * model.bodies()[b].inertia * r.transpose()
}

#[test]
fn the_kinetic_energy_by_finite_differences_is_half_v_m_v() {
    let model = nao();
    let mut rng = Lcg(5);
    for _ in 0..3 {
        let motion = Motion::random(&model, &mut rng);
        let ws = motion.at(&model, 0.0);
        let h = 1e-6;
        let (before, after) = (motion.at(&model, -h), motion.at(&model, h));
        let mut energy = 0.0;
        for (b, body) in model.bodies().iter().enumerate() {
            let c_dot =
                (after.body_centers_of_mass[b] - before.body_centers_of_mass[b]) / (2.0 * h);
            let w = angular_velocity(&model, &motion, b, 0.0);
            energy += 0.5 * body.mass * c_dot.norm_squared()
                + 0.5 * w.dot(&(world_inertia(&model, &ws, b) * w));
        }
        let v = DVector::from_column_slice(&motion.v);
        let m = mass_matrix(&model, &ws);
        assert_relative_eq!(energy, 0.5 * v.dot(&(&m * &v)), max_relative = 1e-7);
    }
}

#[test]
fn it_is_the_rate_of_the_bodies_momenta_by_finite_differences() {
    // D'Alembert: Q = sum_b J_b^T (m_b c_b'' - m_b g, dL_b/dt), every derivative here by finite
    // differences of forward kinematics along the motion, so the Coriolis and centrifugal terms
    // of the recursion are checked too.
    let model = nao();
    let mut rng = Lcg(17);
    let g = default_gravity();
    let n = 6 + model.nq();
    for _ in 0..3 {
        let motion = Motion::random(&model, &mut rng);
        let ws = motion.at(&model, 0.0);
        let (hc, hl) = (1e-4, 1e-3);
        let (before, after) = (motion.at(&model, -hc), motion.at(&model, hc));
        let (before_l, after_l) = (motion.at(&model, -hl), motion.at(&model, hl));
        let mut reference = DVector::zeros(n);
        for (b, body) in model.bodies().iter().enumerate() {
            let c = ws.body_centers_of_mass[b];
            let c_dd = (after.body_centers_of_mass[b].coords - 2.0 * c.coords
                + before.body_centers_of_mass[b].coords)
                / (hc * hc);
            let momentum = |w: &Workspace, t: f64| {
                world_inertia(&model, w, b) * angular_velocity(&model, &motion, b, t)
            };
            let l_dot = (momentum(&after_l, hl) - momentum(&before_l, -hl)) / (2.0 * hl);
            let linear = point_jacobian(&model, &ws, b, &c, true);
            reference += linear.transpose() * (body.mass * (c_dd - g));
            // The angular Jacobian: the base's rotation, then the revolute joints' axes.
            for k in 0..3 {
                reference[3 + k] += l_dot[k];
            }
            for &j in model.supporting_joints(b) {
                if model.joints()[j].kind != JointKind::Prismatic {
                    reference[6 + j] += ws.joint_axes[j].dot(&l_dot);
                }
            }
        }
        let ours = rnea(&model, &ws, &motion.v, &motion.a, &g);
        let scale = reference.amax();
        for k in 0..n {
            assert!(
                (ours[k] - reference[k]).abs() < 2e-6 * scale,
                "entry {k}: {} vs {} (scale {scale})",
                ours[k],
                reference[k]
            );
        }
    }
}

const PLANAR_ARM: &str = r#"<robot name="two_link_arm">
  <link name="base"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="upper"><inertial><origin xyz="LC1 0 0"/><mass value="M1"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="I1" iyz="0" izz="I1"/></inertial></link>
  <link name="lower"><inertial><origin xyz="LC2 0 0"/><mass value="M2"/><inertia ixx="1e-4" ixy="0" ixz="0" iyy="I2" iyz="0" izz="I2"/></inertial></link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="10"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="lower"/><origin xyz="L1 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="10"/></joint>
</robot>"#;

#[test]
fn two_link_planar_arm_matches_its_closed_form() {
    // Uniform rods: l1 = 0.3 m, m1 = 1.2 kg, l2 = 0.25 m, m2 = 0.7 kg; gravity along -y in the
    // arm's plane; the textbook equations of the 2R arm with q measured from x.
    let (l1, m1, l2, m2) = (0.3, 1.2, 0.25, 0.7);
    let (lc1, lc2) = (l1 / 2.0, l2 / 2.0);
    let (i1, i2) = (m1 * l1 * l1 / 12.0, m2 * l2 * l2 / 12.0);
    let text = PLANAR_ARM
        .replace("LC1", &lc1.to_string())
        .replace("LC2", &lc2.to_string())
        .replace("L1", &l1.to_string())
        .replace("M1", &m1.to_string())
        .replace("M2", &m2.to_string())
        .replace("I1", &i1.to_string())
        .replace("I2", &i2.to_string());
    let model = crawlgait_core::model::urdf::from_urdf_str(&text, "arm.urdf").unwrap();
    let g0 = 9.81;
    let gravity = Vector3::new(0.0, -g0, 0.0);
    let mut rng = Lcg(23);
    for _ in 0..20 {
        let q = [rng.uniform(-3.0, 3.0), rng.uniform(-3.0, 3.0)];
        let qd = [rng.uniform(-4.0, 4.0), rng.uniform(-4.0, 4.0)];
        let qdd = [rng.uniform(-10.0, 10.0), rng.uniform(-10.0, 10.0)];
        let ws = placements(&model, &IsometryMatrix3::identity(), &q);
        let v = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, qd[0], qd[1]];
        let a = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, qdd[0], qdd[1]];
        let ours = rnea(&model, &ws, &v, &a, &gravity);
        let (c2, s2) = (q[1].cos(), q[1].sin());
        let m11 = i1 + i2 + m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c2);
        let m12 = i2 + m2 * (lc2 * lc2 + l1 * lc2 * c2);
        let m22 = i2 + m2 * lc2 * lc2;
        let k = m2 * l1 * lc2 * s2;
        let h1 = -k * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]);
        let h2 = k * qd[0] * qd[0];
        let g1 = (m1 * lc1 + m2 * l1) * g0 * q[0].cos() + m2 * lc2 * g0 * (q[0] + q[1]).cos();
        let g2 = m2 * lc2 * g0 * (q[0] + q[1]).cos();
        let tau1 = m11 * qdd[0] + m12 * qdd[1] + h1 + g1;
        let tau2 = m12 * qdd[0] + m22 * qdd[1] + h2 + g2;
        assert_relative_eq!(ours[6], tau1, epsilon = 1e-12, max_relative = 1e-12);
        assert_relative_eq!(ours[7], tau2, epsilon = 1e-12, max_relative = 1e-12);
        // The base holds the arm: the force on it is the arm's momentum rate minus its weight.
        assert_relative_eq!(ours[2], 0.0, epsilon = 1e-12);
    }
}
