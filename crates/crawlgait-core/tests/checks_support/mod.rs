//! The nominal closed-chain stroke of the embedded Nao, shared by the checks' integration tests.
#![allow(dead_code)] // each test file uses a different subset

use crawlgait_core::gait::frames::{ActiveContact, MotionFrame, PhaseKind};
use crawlgait_core::kinematics::crawl_model::CrawlModel;
use crawlgait_core::kinematics::crawl_pose::closed_chain_configuration;
use crawlgait_core::units::deg_to_rad;

/// Sampling of the nominal stroke.
pub const STROKE_RATE_HZ: f64 = 50.0;
pub const STROKE_DURATION_S: f64 = 1.0;

pub fn nao() -> CrawlModel {
    CrawlModel::nao().unwrap().0
}

/// Toes (radius 0) and forearm axis frames (radius: the forearm's) of both sides.
pub fn closed_chain_contacts(model: &CrawlModel) -> Vec<ActiveContact> {
    let mut contacts = Vec::new();
    for side in 0..2 {
        for &frame in &model.frames.toes[side] {
            contacts.push(ActiveContact {
                frame,
                radius_m: 0.0,
            });
        }
        for &frame in &model.frames.forearms[side] {
            contacts.push(ActiveContact {
                frame,
                radius_m: model.geometry.elbow_height,
            });
        }
    }
    contacts
}

/// The nominal stroke: theta3 20, theta4 -7.5 deg, alpha from -45 to -88 deg linearly over 1 s
/// at 50 Hz (51 frames), toes at x = 0.
pub fn stroke_frames(model: &CrawlModel) -> Vec<MotionFrame> {
    stroke_frames_lasting(model, STROKE_DURATION_S)
}

/// The same poses (51 frames) played in `duration_s`.
pub fn stroke_frames_lasting(model: &CrawlModel, duration_s: f64) -> Vec<MotionFrame> {
    let mut ws = model.workspace();
    let contacts = closed_chain_contacts(model);
    let n = (STROKE_DURATION_S * STROKE_RATE_HZ).round() as usize;
    (0..=n)
        .map(|k| {
            let s = k as f64 / n as f64;
            let alpha = -45.0 + (-88.0 + 45.0) * s;
            let parameters = [20.0, -7.5, alpha].map(deg_to_rad);
            let mut q = vec![0.0; model.robot.nq()];
            let (_, base) =
                closed_chain_configuration(model, &mut ws, parameters, 0.0, &mut q).unwrap();
            MotionFrame {
                time_s: s * duration_s,
                q,
                base,
                phase: PhaseKind::ClosedChain,
                segment: "stroke".into(),
                contacts: contacts.clone(),
            }
        })
        .collect()
}
