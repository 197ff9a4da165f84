//! `crawlgait profile`: a robot profile drafted from the robot's URDF, for the user to review.

use anyhow::{Context, Result};
use crawlgait_core::kinematics::profile_draft::draft_profile;
use serde_json::json;

use crate::args::ProfileArgs;

/// Runs the command: the draft's TOML (or JSON) on standard output or into --out, its findings
/// on standard error.
pub fn run(args: &ProfileArgs) -> Result<()> {
    let robot = super::load_robot(&args.robot)?;
    let draft = draft_profile(&robot)
        .with_context(|| format!("drafting a profile for robot {:?}", args.robot.robot))?;
    for finding in &draft.findings {
        eprintln!("finding: {finding}");
    }
    let text = if args.json {
        serde_json::to_string_pretty(&json!({
            "source": robot.source(),
            "profile": draft.profile,
            "findings": draft.findings,
        }))? + "\n"
    } else {
        draft.to_toml(robot.source())?
    };
    match &args.out {
        Some(path) => {
            super::write_file(path, text.as_bytes())?;
            eprintln!(
                "wrote the draft profile {path:?}: review it (the findings above are in its \
                 header) before using it with --profile"
            );
            Ok(())
        }
        None => {
            print!("{text}");
            Ok(())
        }
    }
}
