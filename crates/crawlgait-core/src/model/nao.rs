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

/// The embedded Nao's parsed model (`robots/nao.model.json`): what
/// `from_urdf_str(NAO_URDF, "<embedded nao>")` gives, serialised, with the [`NAO_MODEL_KEY`] it
/// was made from. Reading it takes under 0.3 ms where parsing the URDF takes about 4 ms (a
/// tolerant XML pass and urdf-rs); every command starts with it.
pub const NAO_MODEL_JSON: &str = include_str!("../../robots/nao.model.json");

/// FNV-1a (64 bit) of `texts`, each followed by a 0 byte, carriage returns left out (so a
/// checkout with CRLF line ends has the same key); evaluated at compile time.
const fn fnv1a(texts: &[&str]) -> u64 {
    let mut hash = 0xcbf2_9ce4_8422_2325_u64;
    let mut t = 0;
    while t < texts.len() {
        let bytes = texts[t].as_bytes();
        let mut i = 0;
        while i <= bytes.len() {
            let byte = if i < bytes.len() { bytes[i] } else { 0 };
            if byte != b'\r' {
                hash = (hash ^ byte as u64).wrapping_mul(0x0000_0100_0000_01b3);
            }
            i += 1;
        }
        t += 1;
    }
    hash
}

/// The key of the embedded model: a hash of the URDF and of the code that reads it into a
/// [`RobotModel`] (the URDF reader, the tolerant pre-pass, the inertia checks and the model's
/// own definition), fixed when the crate is compiled. [`nao`] uses `robots/nao.model.json`
/// only when its key is this one, so an edit of any of these files can never be met by a
/// stale model: the URDF is parsed instead (and the test `the_embedded_nao_model_is_current`
/// fails until the file is made anew, see `robots/README.md`).
pub const NAO_MODEL_KEY: u64 = fnv1a(&[
    NAO_URDF,
    include_str!("urdf/mod.rs"),
    include_str!("urdf/collision.rs"),
    include_str!("urdf_sanitize.rs"),
    include_str!("inertia.rs"),
    include_str!("robot.rs"),
]);

/// The serialised form of `robots/nao.model.json`.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct EmbeddedModel {
    /// [`NAO_MODEL_KEY`] as 16 hexadecimal digits.
    key: String,
    model: RobotModel,
}

/// [`NAO_MODEL_KEY`] as the file writes it.
fn key_text() -> String {
    format!("{NAO_MODEL_KEY:016x}")
}

/// The embedded URDF parsed.
fn parse_nao_urdf() -> Result<RobotModel> {
    super::urdf::from_urdf_str(NAO_URDF, "<embedded nao>")
}

/// The embedded model when its key is current, else `None`.
pub fn embedded_nao_model() -> Option<RobotModel> {
    let embedded: EmbeddedModel = serde_json::from_str(NAO_MODEL_JSON).ok()?;
    (embedded.key == key_text()).then_some(embedded.model)
}

/// The text of `robots/nao.model.json` for the embedded URDF and this crate's reader.
pub fn nao_model_json() -> Result<String> {
    let embedded = EmbeddedModel {
        key: key_text(),
        model: parse_nao_urdf()?,
    };
    serde_json::to_string_pretty(&embedded)
        .map(|text| text + "\n")
        .map_err(|e| Error::invalid_parameter("embedded Nao model", "JSON", e.to_string()))
}

/// The embedded Nao, read once and shared: its parsed model when current (see
/// [`NAO_MODEL_KEY`]), else its URDF parsed.
pub fn nao() -> Arc<RobotModel> {
    static NAO: OnceLock<Arc<RobotModel>> = OnceLock::new();
    NAO.get_or_init(|| {
        Arc::new(embedded_nao_model().unwrap_or_else(|| {
            // The embedded file is part of the crate and tested; failing to parse it is a
            // build bug.
            #[allow(clippy::expect_used)]
            parse_nao_urdf().expect("the embedded Nao URDF is valid (tested)")
        }))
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
