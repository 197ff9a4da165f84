//! Wavefront OBJ meshes: their vertices.

use nalgebra::Vector3;

use super::parse_finite;

pub(super) fn parse_obj(bytes: &[u8]) -> Result<Vec<Vector3<f64>>, String> {
    let text = String::from_utf8_lossy(bytes);
    let mut out = Vec::new();
    for (i, raw) in text.lines().enumerate() {
        let line = raw.split('#').next().unwrap_or_default();
        let mut tokens = line.split_whitespace();
        if tokens.next() != Some("v") {
            continue;
        }
        let mut c = [0.0; 3];
        for (k, slot) in c.iter_mut().enumerate() {
            let t = tokens.next().ok_or_else(|| {
                format!("OBJ line {}: \"v\" needs 3 coordinates, found {k}", i + 1)
            })?;
            *slot = parse_finite(t).ok_or_else(|| {
                format!(
                    "OBJ line {}: coordinate \"{t}\" is not a finite number",
                    i + 1
                )
            })?;
        }
        out.push(Vector3::new(c[0], c[1], c[2]));
    }
    Ok(out)
}
