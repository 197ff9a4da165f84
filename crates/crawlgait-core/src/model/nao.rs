//! The embedded Nao H25 V5 and robot lookup by name or path.
//!
//! The embedded file (`robots/nao.urdf` in this crate; its README documents every figure's source)
//! carries the official kinematics and inertials of SoftBank's Nao H25 V5 URDF (qiBullet 1.4.6),
//! without the finger joints, with primitive collision shapes and the contact frames the crawl
//! needs.

use std::path::Path;
use std::sync::{Arc, OnceLock};

use super::RobotModel;
use crate::{Error, Result};

/// The embedded Nao URDF text.
pub const NAO_URDF: &str = include_str!("../../robots/nao.urdf");

/// Names accepted by [`load_robot`] for embedded robots.
pub const EMBEDDED_ROBOTS: &[&str] = &["nao"];

/// The embedded Nao, parsed once and shared.
pub fn nao() -> Arc<RobotModel> {
    static NAO: OnceLock<Arc<RobotModel>> = OnceLock::new();
    NAO.get_or_init(|| {
        // The embedded file is part of the crate and tested; failing to parse it is a build bug.
        #[allow(clippy::expect_used)]
        Arc::new(
            super::urdf::from_urdf_str(NAO_URDF, "<embedded nao>")
                .expect("the embedded Nao URDF is valid (tested)"),
        )
    })
    .clone()
}

/// Loads a robot: an embedded one by name (`nao`), or any URDF file by path.
pub fn load_robot(spec: &str) -> Result<Arc<RobotModel>> {
    load_robot_with(spec, super::urdf::UrdfOptions::default())
}

/// [`load_robot`] with URDF reading options (the embedded Nao needs none: it is valid as is).
pub fn load_robot_with(spec: &str, options: super::urdf::UrdfOptions) -> Result<Arc<RobotModel>> {
    if spec.eq_ignore_ascii_case("nao") {
        return Ok(nao());
    }
    let path = Path::new(spec);
    let looks_like_path =
        spec.contains('/') || spec.contains('\\') || spec.to_ascii_lowercase().ends_with(".urdf");
    if looks_like_path || path.exists() {
        return Ok(Arc::new(super::urdf::from_urdf_file_with(path, options)?));
    }
    Err(Error::Unknown {
        kind: "robot",
        name: spec.to_string(),
        known: format!("{} or a path to a .urdf file", EMBEDDED_ROBOTS.join(", ")),
    })
}
