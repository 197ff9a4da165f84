//! STL meshes, binary and ASCII: their vertices.

use nalgebra::Vector3;

use super::parse_finite;

pub(super) fn starts_with_solid(bytes: &[u8]) -> bool {
    let start = bytes
        .iter()
        .position(|b| !b.is_ascii_whitespace())
        .unwrap_or(bytes.len());
    bytes
        .get(start..start + 5)
        .is_some_and(|w| w.eq_ignore_ascii_case(b"solid"))
}

pub(super) fn parse_stl(bytes: &[u8]) -> Result<Vec<Vector3<f64>>, String> {
    let solid = starts_with_solid(bytes);
    let len = bytes.len() as u64;
    let Some(&[a, b, c, d]) = bytes.get(80..84) else {
        if solid {
            return parse_ascii_stl(bytes);
        }
        return Err(format!(
            "STL: the file has {len} bytes, too short for a binary STL (84-byte header) \
             and it does not start with \"solid\" as an ASCII STL does"
        ));
    };
    let count = u64::from(u32::from_le_bytes([a, b, c, d]));
    let needed = 84 + 50 * count;
    let room = (len - 84) / 50;
    if needed == len {
        return parse_binary_stl(bytes, count);
    }
    if !solid {
        if needed < len {
            return parse_binary_stl(bytes, count);
        }
        return Err(format!(
            "binary STL says {count} triangles but the file has room for {room} \
             ({len} bytes, {needed} needed)"
        ));
    }
    match parse_ascii_stl(bytes) {
        Ok(vertices) if !vertices.is_empty() => Ok(vertices),
        _ if needed < len => parse_binary_stl(bytes, count),
        Ok(_) => Err(format!(
            "STL: the file starts with \"solid\" but has no ASCII \"vertex\" lines; \
             nor is it a binary STL: its header says {count} triangles \
             but the file has room for {room}"
        )),
        Err(e) => Err(format!(
            "{e}; nor is it a binary STL: its header says {count} triangles \
             but the file has room for {room}"
        )),
    }
}

pub(super) fn parse_binary_stl(bytes: &[u8], count: u64) -> Result<Vec<Vector3<f64>>, String> {
    let end = usize::try_from(84 + 50 * count)
        .map_err(|_| format!("binary STL: {count} triangles is too many"))?;
    let body = bytes
        .get(84..end)
        .ok_or_else(|| format!("binary STL says {count} triangles but the file is too short"))?;
    let mut out = Vec::with_capacity(body.len() / 50 * 3);
    for (index, triangle) in body.chunks_exact(50).enumerate() {
        for corner in 0..3 {
            let base = 12 + 12 * corner;
            let x = le_f32(triangle, base);
            let y = le_f32(triangle, base + 4);
            let z = le_f32(triangle, base + 8);
            let v = Vector3::new(f64::from(x), f64::from(y), f64::from(z));
            if !v.iter().all(|c| c.is_finite()) {
                return Err(format!(
                    "binary STL: triangle {index} has a non-finite vertex coordinate"
                ));
            }
            out.push(v);
        }
    }
    Ok(out)
}

pub(super) fn le_f32(chunk: &[u8], offset: usize) -> f32 {
    chunk
        .get(offset..offset + 4)
        .and_then(|s| <[u8; 4]>::try_from(s).ok())
        .map_or(f32::NAN, f32::from_le_bytes)
}

pub(super) fn parse_ascii_stl(bytes: &[u8]) -> Result<Vec<Vector3<f64>>, String> {
    let text = String::from_utf8_lossy(bytes);
    let mut tokens = text
        .lines()
        .enumerate()
        .flat_map(|(i, line)| line.split_whitespace().map(move |t| (i + 1, t)));
    let mut out = Vec::new();
    while let Some((line, token)) = tokens.next() {
        if !token.eq_ignore_ascii_case("vertex") {
            continue;
        }
        let mut c = [0.0; 3];
        for (k, slot) in c.iter_mut().enumerate() {
            let (at, t) = tokens.next().ok_or_else(|| {
                format!("ASCII STL line {line}: \"vertex\" needs 3 coordinates, found {k}")
            })?;
            *slot = parse_finite(t).ok_or_else(|| {
                format!("ASCII STL line {at}: vertex coordinate \"{t}\" is not a finite number")
            })?;
        }
        out.push(Vector3::new(c[0], c[1], c[2]));
    }
    Ok(out)
}
