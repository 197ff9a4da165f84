//! Why a resting-pose scan found nothing: the counts of the error path's second scan
//! ([`super::resting_pose`]), and their text.

use super::{CLEARANCE_SCALE_M, Evaluator, MARGIN_SCALE_RAD, MIN_SCORE, Rejection};
use crate::kinematics::crawl_model::CrawlModel;
use crate::kinematics::crawl_pose::{limit_excess, lowest_collision_body_of};

/// Why a scan found no resting pose: counted on the error path only ([`resting_pose`]).
#[derive(Debug, Clone, Default)]
pub(super) struct Diagnosis {
    /// Scan points whose pose solves.
    pub(super) solved: usize,
    /// The lowest point of the trunk over them (m).
    pub(super) lowest_trunk_m: Option<f64>,
    /// Crossings of the trunk's lowest point with the floor (candidate poses).
    pub(super) crossings: usize,
    /// ... whose pose does not solve at the crossing.
    pub(super) unsolved: usize,
    /// ... where no support set touches the floor (the trunk rests on another of its points).
    pub(super) no_support: usize,
    /// ... beyond a joint limit, by the joint furthest beyond.
    pub(super) limit_joints: std::collections::BTreeMap<usize, usize>,
    /// ... with another body in the floor, by the lowest such body.
    pub(super) floor_bodies: std::collections::BTreeMap<usize, usize>,
    /// Candidates below [`MIN_SCORE`].
    pub(super) low_score: usize,
    /// The best-scoring candidate's clearance (m) with the body that sets it, and its
    /// joint-limit margin (rad) with the joint that sets it.
    pub(super) best: Option<(f64, usize, f64, usize)>,
    /// Candidates on a support set not allowed here.
    pub(super) other_support: usize,
}

impl Diagnosis {
    pub(super) fn merge(mut self, other: Diagnosis) -> Diagnosis {
        self.solved += other.solved;
        self.lowest_trunk_m = match (self.lowest_trunk_m, other.lowest_trunk_m) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        };
        self.crossings += other.crossings;
        self.unsolved += other.unsolved;
        self.no_support += other.no_support;
        for (j, n) in other.limit_joints {
            *self.limit_joints.entry(j).or_insert(0) += n;
        }
        for (b, n) in other.floor_bodies {
            *self.floor_bodies.entry(b).or_insert(0) += n;
        }
        self.low_score += other.low_score;
        self.other_support += other.other_support;
        self
    }

    /// The reasons, for the error message.
    pub(super) fn text(&self, model: &CrawlModel) -> String {
        let Some(lowest) = self.lowest_trunk_m else {
            return "no scanned pose solves".into();
        };
        if self.crossings == 0 {
            return format!(
                "the trunk never reaches the floor: of the {} scanned poses that solve, its lowest \
                 point comes down to {:.1} mm {} it",
                self.solved,
                1e3 * lowest.abs(),
                if lowest > 0.0 { "above" } else { "below" }
            );
        }
        let most = |counts: &std::collections::BTreeMap<usize, usize>,
                    name: &dyn Fn(usize) -> String,
                    label: &str| {
            let mut v: Vec<(usize, usize)> = counts.iter().map(|(&i, &n)| (i, n)).collect();
            v.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
            let total: usize = v.iter().map(|(_, n)| n).sum();
            let names: Vec<String> = v
                .iter()
                .take(3)
                .map(|&(i, n)| format!("{} {n}", name(i)))
                .collect();
            if names.is_empty() {
                (total, String::new())
            } else {
                (total, format!(" ({label}: {})", names.join(", ")))
            }
        };
        let robot = &model.robot;
        let (beyond, joints) = most(
            &self.limit_joints,
            &|j| robot.joints()[j].name.clone(),
            "the furthest beyond",
        );
        let (in_floor, bodies) = most(
            &self.floor_bodies,
            &|b| robot.bodies()[b].name.clone(),
            "the lowest",
        );
        let best = self
            .best
            .map_or(String::new(), |(clearance, body, margin, joint)| {
                format!(
                    " (the best clears the floor by {:.3} mm ({}) and its joints' limits by \
                     {:.5} rad ({}); a resting pose needs {:.1} mm and {:.4} rad)",
                    1e3 * clearance,
                    robot.bodies()[body].name,
                    margin,
                    robot.joints()[joint].name,
                    1e3 * MIN_SCORE * CLEARANCE_SCALE_M,
                    MIN_SCORE * MARGIN_SCALE_RAD
                )
            });
        format!(
            "of {} poses with the trunk's lowest point on the floor, {beyond} put a joint beyond \
             its limits{joints}, {in_floor} put another body in the floor{bodies}, {} rest on no \
             support set, {} do not solve; of the rest, {} clear the floor or the limits by too \
             little{best} and {} rest on a support not allowed here",
            self.crossings, self.no_support, self.unsolved, self.low_score, self.other_support
        )
    }
}

impl Diagnosis {
    /// Counts a crossing rejected for `why`, the evaluator holding its configuration.
    pub(super) fn count(&mut self, why: Rejection, eval: &Evaluator<'_>) {
        match why {
            Rejection::Unsolved => self.unsolved += 1,
            Rejection::NoSupport => self.no_support += 1,
            Rejection::OthersInFloor => {
                let body = lowest_other_body(eval);
                *self.floor_bodies.entry(body).or_insert(0) += 1;
            }
            Rejection::Limits => {
                let q = &eval.q;
                let worst = (0..q.len())
                    .map(|j| (limit_excess(&eval.model.robot, j, q[j]), j))
                    .max_by(|a, b| a.0.total_cmp(&b.0))
                    .map_or(0, |(_, j)| j);
                *self.limit_joints.entry(worst).or_insert(0) += 1;
            }
        }
    }
}

/// The body, neither the trunk's nor a contact's, whose shape is lowest in the evaluator's last
/// configuration.
pub(super) fn lowest_other_body(eval: &Evaluator<'_>) -> usize {
    lowest_collision_body_of(&eval.model.robot, &eval.ws, |b| {
        !eval.trunk_bodies.contains(&b) && !eval.contact_bodies.contains(&b)
    })
}
