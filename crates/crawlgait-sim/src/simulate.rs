//! A motion played on the robot in the engine: settle on the first frame, play the cycles,
//! measure (see [`SimReport`]).

use std::time::Instant;

use crawlgait_core::model::{RobotModel, Workspace};
use nalgebra::{IsometryMatrix3, Point3, Translation3};

use crate::error::{Result, SimError};
use crate::measure::{Attitude, wrap_angle};
use crate::motion::Motion;
use crate::report::{
    BodyContact, ContactSlip, Criterion, JointStats, JointTrace, RootPath, SegmentReport,
    SimReport, SimSummary,
};
use crate::servo::Servos;
use crate::settings::SimSettings;
use crate::world::RobotWorld;

/// Normal force (N) above which a body counts as touching the floor.
pub const TOUCH_FORCE_N: f64 = 0.01;
/// Roll (rad) beyond which the robot has fallen onto its side (45 deg).
pub const FALL_ROLL_RAD: f64 = std::f64::consts::FRAC_PI_4;
/// Slack (rad) on the position limits before a measured joint counts as beyond them: the
/// engine's limits are constraints solved to its tolerance.
pub const POSITION_LIMIT_SLACK_RAD: f64 = 1e-3;

/// The pass conditions of issue #12 for a simulated crawl.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Conditions {
    /// Largest |heading change| per cycle (rad). 1 deg.
    pub yaw_drift_per_cycle_rad: f64,
    /// Largest |sideways drift| per cycle (m). 5 mm.
    pub lateral_drift_per_cycle_m: f64,
    /// Largest |measured - predicted| / predicted speed. 10 %.
    pub speed_error_fraction: f64,
    /// Largest share of steps a motor may spend at its torque limit. 2 %.
    pub at_limit_fraction: f64,
    /// Highest point of the body (m). 0.22 m.
    pub profile_height_m: f64,
}

impl Default for Conditions {
    fn default() -> Self {
        Self {
            yaw_drift_per_cycle_rad: 1f64.to_radians(),
            lateral_drift_per_cycle_m: 0.005,
            speed_error_fraction: 0.10,
            at_limit_fraction: 0.02,
            profile_height_m: 0.22,
        }
    }
}

#[derive(Default, Clone)]
struct JointAccumulator {
    peak: f64,
    at_limit: usize,
    steps: usize,
    err_sq: f64,
    err_max: f64,
    tau_sq_dt: f64,
}

impl JointAccumulator {
    fn add(&mut self, tau: f64, saturated: bool, err: f64, dt: f64) {
        self.peak = self.peak.max(tau.abs());
        self.at_limit += usize::from(saturated);
        self.steps += 1;
        self.err_sq += err * err;
        self.err_max = self.err_max.max(err.abs());
        self.tau_sq_dt += tau * tau * dt;
    }

    fn stats(&self, joint: &str, limit: f64, cycles: usize) -> JointStats {
        let n = self.steps.max(1) as f64;
        JointStats {
            joint: joint.to_string(),
            peak_torque_nm: self.peak,
            peak_torque_fraction: if limit > 0.0 { self.peak / limit } else { 0.0 },
            at_limit_fraction: self.at_limit as f64 / n,
            tracking_rms_rad: (self.err_sq / n).sqrt(),
            tracking_max_rad: self.err_max,
            torque_squared_integral_per_cycle_n2m2s: self.tau_sq_dt / cycles.max(1) as f64,
        }
    }
}

struct SegmentAccumulator {
    joints: Vec<JointAccumulator>,
    touching: Vec<usize>,
    force: Vec<f64>,
    steps: usize,
    /// Per planned support: start position of the current instance, sum of net slips, count,
    /// max distance.
    slip_start: Vec<Option<Point3<f64>>>,
    slip_net_sum: Vec<f64>,
    slip_count: Vec<usize>,
    slip_max: Vec<f64>,
    last_point: Vec<Point3<f64>>,
}

/// The floor point of a support: its frame's origin, `radius` lower.
fn support_point(world: &RobotWorld, frame: usize, radius: f64) -> Point3<f64> {
    let model = world.model();
    let f = model.frame(frame);
    let placement = world.body_placement(f.body) * f.placement;
    let mut p = Point3::from(placement.translation.vector);
    p.z -= radius;
    p
}

fn horizontal(a: &Point3<f64>, b: &Point3<f64>) -> f64 {
    ((a.x - b.x).powi(2) + (a.y - b.y).powi(2)).sqrt()
}

fn fill_workspace(world: &RobotWorld, ws: &mut Workspace) {
    for b in 0..world.model().bodies().len() {
        ws.body_placements[b] = world.body_placement(b);
    }
}

/// Plays `motion` on `model` for `cycles` cycles (after [`SimSettings::settle_s`] of holding
/// its first frame) and measures it.
pub fn simulate(
    model: &RobotModel,
    motion: &Motion,
    cycles: usize,
    settings: &SimSettings,
    conditions: &Conditions,
) -> Result<SimReport> {
    simulate_with_progress(model, motion, cycles, settings, conditions, &|| {})
}

/// [`simulate`], calling `cycle_done` each time a cycle has been played (`cycles` times in all,
/// for a progress bar).
pub fn simulate_with_progress(
    model: &RobotModel,
    motion: &Motion,
    cycles: usize,
    settings: &SimSettings,
    conditions: &Conditions,
    cycle_done: &dyn Fn(),
) -> Result<SimReport> {
    let started = Instant::now();
    settings.validate()?;
    if !(1..=10_000).contains(&cycles) {
        return Err(SimError::Setting {
            name: "cycles",
            value: cycles.to_string(),
            reason: "must be 1 to 10,000".into(),
        });
    }
    let period = motion.duration_s();
    if period <= 0.0 {
        return Err(SimError::Motion {
            source_name: motion.source.clone(),
            field: "times".into(),
            value: format!("{period} s"),
            reason: "a motion must last longer than 0 s".into(),
        });
    }
    if cycles > 1 && !motion.is_cycle() {
        return Err(SimError::Motion {
            source_name: motion.source.clone(),
            field: "angles".into(),
            value: "last frame".into(),
            reason: "differs from the first by more than 1e-6 rad: it cannot be repeated; play it with --cycles 1".into(),
        });
    }
    let nq = model.nq();
    let nb = model.bodies().len();
    let mut servos = Servos::new(model, settings);
    let base0 = motion.start_placement(model);
    let mut world = RobotWorld::new(model, settings, &motion.q[0], &base0)?;
    let dt = settings.time_step_s;
    let mut ws = Workspace::new(model);

    let mut q = vec![0.0; nq];
    let (mut q_ref, mut v_ref) = (vec![0.0; nq], vec![0.0; nq]);
    let mut overshoot = 0.0f64;
    let mut normal = vec![0.0; nb];
    let mut steps = 0usize;

    // Settle: hold the first frame.
    let settle_steps = (settings.settle_s / dt).round() as usize;
    motion.targets(0.0, &mut q_ref, &mut v_ref);
    for _ in 0..settle_steps {
        servos.step(&mut world, &q_ref, &v_ref)?;
        steps += 1;
    }
    let start_root = world.body_placement(0);
    let settle_drift_m = (start_root.translation.vector - base0.translation.vector).norm();

    let n_seg = motion.segments.len();
    let mut segs: Vec<SegmentAccumulator> = motion
        .segments
        .iter()
        .map(|s| SegmentAccumulator {
            joints: vec![JointAccumulator::default(); nq],
            touching: vec![0; nb],
            force: vec![0.0; nb],
            steps: 0,
            slip_start: vec![None; s.supports.len()],
            slip_net_sum: vec![0.0; s.supports.len()],
            slip_count: vec![0; s.supports.len()],
            slip_max: vec![0.0; s.supports.len()],
            last_point: vec![Point3::origin(); s.supports.len()],
        })
        .collect();
    let mut whole = vec![JointAccumulator::default(); nq];

    let play_steps = ((cycles as f64 * period) / dt).round() as usize;
    let mut path = RootPath::default();
    let mut trace = JointTrace {
        joints: model.joints().iter().map(|j| j.name.clone()).collect(),
        ..JointTrace::default()
    };
    let frame_times = &motion.times_s;
    let mut next_sample = (0usize, 0usize); // (cycle, frame)
    let mut cycle_roots: Vec<IsometryMatrix3<f64>> = vec![start_root];
    let (mut roll_min, mut roll_max) = (f64::INFINITY, f64::NEG_INFINITY);
    let (mut pitch_min, mut pitch_max) = (f64::INFINITY, f64::NEG_INFINITY);
    let mut fall_time_s = None;
    let (mut highest, mut lowest) = (f64::NEG_INFINITY, f64::INFINITY);
    let mut limit_excess = (0.0f64, None::<usize>);
    let mut current_segment: Option<usize> = None;

    let record = |world: &RobotWorld, path: &mut RootPath, t: f64| {
        let root = world.body_placement(0);
        let a = Attitude::of(&root);
        path.time_s.push(t);
        path.x_m.push(root.translation.x);
        path.y_m.push(root.translation.y);
        path.z_m.push(root.translation.z);
        path.heading_rad.push(a.heading_rad);
        path.pitch_rad.push(a.pitch_rad);
        path.roll_rad.push(a.roll_rad);
    };

    let mut cycles_reported = 0;
    for k in 0..=play_steps {
        let t = k as f64 * dt;
        let cycle = ((t / period).floor() as usize).min(cycles - 1);
        while cycles_reported < cycle {
            cycle_done();
            cycles_reported += 1;
        }
        let t_in = t - cycle as f64 * period;
        world.joint_positions(&mut q);

        // Samples at the frame times (and the cycle boundaries).
        while next_sample.0 < cycles {
            let (c, f) = next_sample;
            let ts = c as f64 * period + frame_times[f];
            if ts > t + 0.5 * dt {
                break;
            }
            record(&world, &mut path, ts);
            fill_workspace(&world, &mut ws);
            let (lo, hi) =
                crawlgait_core::kinematics::crawl_pose::collision_height_range(model, &ws);
            lowest = lowest.min(lo);
            highest = highest.max(hi);
            if c == cycles - 1 {
                trace.time_s.push(ts);
                trace.position_rad.push(q.clone());
                trace.torque_nm.push(servos.torques_nm.clone());
            }
            if f + 1 == frame_times.len() {
                cycle_roots.push(world.body_placement(0));
                next_sample = (c + 1, 1);
            } else {
                next_sample = (c, f + 1);
            }
        }
        let root = world.body_placement(0);
        let attitude = Attitude::of(&root);
        roll_min = roll_min.min(attitude.roll_rad);
        roll_max = roll_max.max(attitude.roll_rad);
        pitch_min = pitch_min.min(attitude.pitch_rad);
        pitch_max = pitch_max.max(attitude.pitch_rad);
        if fall_time_s.is_none()
            && (attitude.roll_rad.abs() > FALL_ROLL_RAD || attitude.on_its_back)
        {
            fall_time_s = Some(t);
        }
        for (j, joint) in model.joints().iter().enumerate() {
            let l = joint.limits;
            let excess = (l.lower - q[j]).max(q[j] - l.upper);
            if excess > limit_excess.0 {
                limit_excess = (excess, Some(j));
            }
        }
        if k == play_steps {
            break;
        }

        // Segment bookkeeping: slip over each segment instance.
        let seg = motion.segment_at(t_in);
        if seg != current_segment {
            if let Some(s) = current_segment {
                close_segment(&mut segs[s]);
            }
            if let Some(s) = seg {
                for (i, &(frame, radius)) in motion.segments[s].supports.iter().enumerate() {
                    segs[s].slip_start[i] = Some(support_point(&world, frame, radius));
                }
            }
            current_segment = seg;
        }
        if let Some(s) = seg {
            for (i, &(frame, radius)) in motion.segments[s].supports.iter().enumerate() {
                let p = support_point(&world, frame, radius);
                if let Some(start) = segs[s].slip_start[i] {
                    segs[s].slip_max[i] = segs[s].slip_max[i].max(horizontal(&p, &start));
                }
                segs[s].last_point[i] = p;
            }
        }

        motion.targets(t_in, &mut q_ref, &mut v_ref);
        servos.step(&mut world, &q_ref, &v_ref)?;
        steps += 1;
        let (tau, saturated) = (&servos.torques_nm, &servos.saturated);
        for (t, g) in tau.iter().zip(&servos.gains) {
            if g.limit_nm > 0.0 {
                overshoot = overshoot.max(t.abs() / g.limit_nm - 1.0);
            }
        }
        world.floor_normal_forces(&mut normal);

        for j in 0..nq {
            let err = q_ref[j] - q[j];
            whole[j].add(tau[j], saturated[j], err, dt);
            if let Some(s) = seg {
                segs[s].joints[j].add(tau[j], saturated[j], err, dt);
            }
        }
        if let Some(s) = seg {
            segs[s].steps += 1;
            for (b, &force) in normal.iter().enumerate() {
                if force > TOUCH_FORCE_N {
                    segs[s].touching[b] += 1;
                    segs[s].force[b] += force;
                }
            }
        }
    }
    if let Some(s) = current_segment {
        close_segment(&mut segs[s]);
    }
    while cycles_reported < cycles {
        cycle_done();
        cycles_reported += 1;
    }

    // Per-cycle progress.
    let mut forward_each = Vec::with_capacity(cycles);
    let (mut lateral_sum, mut yaw_sum) = (0.0, 0.0);
    for w in cycle_roots.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        forward_each.push(b.translation.x - a.translation.x);
        lateral_sum += b.translation.y - a.translation.y;
        yaw_sum += wrap_angle(Attitude::of(b).heading_rad - Attitude::of(a).heading_rad);
    }
    let played = forward_each.len().max(1) as f64;
    let forward_per_cycle_m = forward_each.iter().sum::<f64>() / played;
    let last_root = cycle_roots.last().copied().unwrap_or(start_root);
    let mean_speed_m_s =
        (last_root.translation.x - start_root.translation.x) / (cycles as f64 * period);
    let predicted_speed_m_s = motion.forward_distance_m.map(|d| d / period);

    let limits: Vec<f64> = servos.gains.iter().map(|g| g.limit_nm).collect();
    let joints: Vec<JointStats> = model
        .joints()
        .iter()
        .enumerate()
        .map(|(j, joint)| whole[j].stats(&joint.name, limits[j], cycles))
        .collect();
    let (max_at_limit_joint, max_at_limit_fraction) = joints
        .iter()
        .map(|s| (s.joint.clone(), s.at_limit_fraction))
        .fold(
            (String::new(), 0.0),
            |acc, x| if x.1 > acc.1 { x } else { acc },
        );

    let segments: Vec<SegmentReport> = (0..n_seg)
        .map(|s| {
            let acc = &segs[s];
            let plan = &motion.segments[s];
            let planned_bodies: Vec<usize> = plan
                .supports
                .iter()
                .map(|&(f, _)| model.frame(f).body)
                .collect();
            let n = acc.steps.max(1) as f64;
            let contacts = (0..nb)
                .filter(|&b| acc.touching[b] > 0 || planned_bodies.contains(&b))
                .map(|b| BodyContact {
                    body: model.bodies()[b].name.clone(),
                    planned: planned_bodies.contains(&b),
                    touching_fraction: acc.touching[b] as f64 / n,
                    mean_normal_force_n: if acc.touching[b] > 0 {
                        acc.force[b] / acc.touching[b] as f64
                    } else {
                        0.0
                    },
                })
                .collect();
            let slip = plan
                .supports
                .iter()
                .enumerate()
                .map(|(i, &(f, _))| ContactSlip {
                    frame: model.frame(f).name.clone(),
                    mean_slip_m: acc.slip_net_sum[i] / acc.slip_count[i].max(1) as f64,
                    max_slip_m: acc.slip_max[i],
                })
                .collect();
            SegmentReport {
                name: plan.name.clone(),
                start_s: plan.start_s,
                end_s: plan.end_s,
                joints: model
                    .joints()
                    .iter()
                    .enumerate()
                    .map(|(j, joint)| acc.joints[j].stats(&joint.name, limits[j], cycles))
                    .collect(),
                contacts,
                slip,
            }
        })
        .collect();

    let planned_root_path = motion.planned_base.as_ref().map(|base| {
        // The plan's path, shifted to start where the settled robot starts.
        let offset = start_root.translation.vector - base[0].translation.vector;
        let mut p = RootPath::default();
        let d = motion.forward_distance_m.unwrap_or(0.0);
        for c in 0..cycles {
            for (f, placement) in base.iter().enumerate().skip(usize::from(c > 0)) {
                let shifted =
                    Translation3::from(offset + nalgebra::Vector3::new(d * c as f64, 0.0, 0.0))
                        * placement;
                let a = Attitude::of(&shifted);
                p.time_s.push(c as f64 * period + frame_times[f]);
                p.x_m.push(shifted.translation.x);
                p.y_m.push(shifted.translation.y);
                p.z_m.push(shifted.translation.z);
                p.heading_rad.push(a.heading_rad);
                p.pitch_rad.push(a.pitch_rad);
                p.roll_rad.push(a.roll_rad);
            }
        }
        p
    });

    let wall_time_s = started.elapsed().as_secs_f64();
    let simulated_s = steps as f64 * dt;
    let summary = SimSummary {
        predicted_forward_per_cycle_m: motion.forward_distance_m,
        predicted_speed_m_s,
        forward_per_cycle_m,
        forward_each_cycle_m: forward_each,
        mean_speed_m_s,
        lateral_drift_per_cycle_m: lateral_sum / played,
        yaw_drift_per_cycle_rad: yaw_sum / played,
        roll_min_rad: roll_min,
        roll_max_rad: roll_max,
        pitch_min_rad: pitch_min,
        pitch_max_rad: pitch_max,
        fell: fall_time_s.is_some(),
        fall_time_s,
        highest_point_m: highest,
        lowest_point_m: lowest,
        max_position_limit_excess_rad: limit_excess.0,
        max_position_limit_excess_joint: limit_excess.1.map(|j| model.joints()[j].name.clone()),
        max_at_limit_fraction,
        max_at_limit_joint,
        max_limit_overshoot_fraction: overshoot.max(0.0),
        settle_drift_m,
        real_time_factor: if wall_time_s > 0.0 {
            simulated_s / wall_time_s
        } else {
            f64::INFINITY
        },
        wall_time_s,
        steps,
    };
    let criteria = criteria(&summary, conditions);
    let passed = criteria.iter().all(|c| c.passed);
    Ok(SimReport {
        robot: model.name().to_string(),
        motion: motion.source.clone(),
        cycles,
        cycle_duration_s: period,
        settings: settings.clone(),
        servos: servos.gains,
        excluded_self_collision_pairs: world.excluded_pairs(),
        summary,
        criteria,
        passed,
        segments,
        joints,
        root_path: path,
        planned_root_path,
        last_cycle: trace,
    })
}

fn close_segment(acc: &mut SegmentAccumulator) {
    for i in 0..acc.slip_start.len() {
        if let Some(start) = acc.slip_start[i].take() {
            acc.slip_net_sum[i] += horizontal(&acc.last_point[i], &start);
            acc.slip_count[i] += 1;
        }
    }
}

fn criteria(s: &SimSummary, c: &Conditions) -> Vec<Criterion> {
    let mut out = vec![
        Criterion {
            name: "fell".into(),
            value: f64::from(u8::from(s.fell)),
            limit: 0.0,
            passed: !s.fell,
        },
        Criterion {
            name: "abs_yaw_drift_per_cycle_rad".into(),
            value: s.yaw_drift_per_cycle_rad.abs(),
            limit: c.yaw_drift_per_cycle_rad,
            passed: s.yaw_drift_per_cycle_rad.abs() < c.yaw_drift_per_cycle_rad,
        },
        Criterion {
            name: "abs_lateral_drift_per_cycle_m".into(),
            value: s.lateral_drift_per_cycle_m.abs(),
            limit: c.lateral_drift_per_cycle_m,
            passed: s.lateral_drift_per_cycle_m.abs() < c.lateral_drift_per_cycle_m,
        },
    ];
    if let Some(predicted) = s.predicted_speed_m_s.filter(|p| *p > 0.0) {
        let e = (s.mean_speed_m_s - predicted).abs() / predicted;
        out.push(Criterion {
            name: "speed_error_fraction".into(),
            value: e,
            limit: c.speed_error_fraction,
            passed: e <= c.speed_error_fraction,
        });
    }
    out.push(Criterion {
        name: "max_at_torque_limit_fraction".into(),
        value: s.max_at_limit_fraction,
        limit: c.at_limit_fraction,
        passed: s.max_at_limit_fraction <= c.at_limit_fraction,
    });
    out.push(Criterion {
        name: "max_position_limit_excess_rad".into(),
        value: s.max_position_limit_excess_rad,
        limit: POSITION_LIMIT_SLACK_RAD,
        passed: s.max_position_limit_excess_rad <= POSITION_LIMIT_SLACK_RAD,
    });
    out.push(Criterion {
        name: "profile_height_m".into(),
        value: s.highest_point_m,
        limit: c.profile_height_m,
        passed: s.highest_point_m <= c.profile_height_m,
    });
    out
}
