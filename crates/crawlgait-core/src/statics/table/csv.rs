//! The CSV form of a [`TorqueTable`], for people and spreadsheets.
//!
//! ```text
//! # crawlgait torque table
//! # source: crawlgait quasi-static QP
//! # axis theta3: min_rad=-0.08726646259971647 step_rad=0.04363323129985824 count=21
//! # axis theta4: ...
//! # axis alpha: ...
//! theta3_deg,theta4_deg,alpha_deg,status,<J>_nm...,<J>_rad...,<C>_fx_n,<C>_fy_n,<C>_fz_n...,limit_violations
//! -5.000000000,-30.000000000,-90.000000000,ok,0.123,...,RKneePitch;torque
//! ```
//!
//! One row per grid point, written in grid index order (alpha fastest); the reader accepts any
//! row order and places each row by its key. Keys are degrees with 9 decimals; every other number
//! is printed in shortest round-trip form (so it loads back exactly), `nan` for NaN. The status is
//! a lowercase word ([`PoseStatus`]); `limit_violations` joins names with `;`. The `# axis`
//! comments carry the exact grid; without them the grid is inferred from the keys.

use std::fmt::Write as _;
use std::path::Path;

use rayon::prelude::*;

use super::{PoseRecord, PoseStatus, TorqueTable};
use crate::statics::grid::{AXIS_NAMES, Grid3, GridAxis, infer_axis};
use crate::units::{deg_to_rad, rad_to_deg};
use crate::{Error, Result};

/// The key columns of the CSV header (degrees).
pub const KEY_COLUMNS: [&str; 3] = ["theta3_deg", "theta4_deg", "alpha_deg"];
/// How far (radians) a row's key may be from its grid node.
pub const KEY_TOLERANCE_RAD: f64 = 1e-7;

/// Formats a number in shortest round-trip form: `nan`, `inf`, `-inf`, plain decimals for
/// moderate magnitudes and exponent form for very small or large ones.
pub fn format_number(x: f64) -> String {
    let mut out = String::new();
    push_number(&mut out, x);
    out
}

/// [`format_number`] appended to `out` (no allocation of its own).
fn push_number(out: &mut String, x: f64) {
    if x.is_nan() {
        out.push_str("nan");
    } else if x.is_infinite() {
        out.push_str(if x > 0.0 { "inf" } else { "-inf" });
    } else if x != 0.0 && (x.abs() < 1e-5 || x.abs() >= 1e16) {
        let _ = write!(out, "{x:e}");
    } else {
        let _ = write!(out, "{x}");
    }
}

/// Poses per piece of text formatted on one thread by [`TorqueTable::to_csv`].
const CSV_CHUNK_POSES: usize = 256;

impl TorqueTable {
    /// The header line of [`TorqueTable::to_csv`] (no line break).
    pub fn csv_header(&self) -> String {
        let mut columns: Vec<String> = KEY_COLUMNS.iter().map(|s| s.to_string()).collect();
        columns.push("status".into());
        columns.extend(self.torque_names.iter().map(|n| format!("{n}_nm")));
        columns.extend(self.angle_names.iter().map(|n| format!("{n}_rad")));
        for contact in &self.contact_names {
            for axis in ["fx", "fy", "fz"] {
                columns.push(format!("{contact}_{axis}_n"));
            }
        }
        columns.push("limit_violations".into());
        columns.join(",")
    }

    /// The table as CSV text (see the module documentation).
    pub fn to_csv(&self) -> String {
        let mut out = String::with_capacity(64 * (self.poses.len() + 8));
        out.push_str("# crawlgait torque table\n");
        let _ = writeln!(out, "# source: {}", self.source);
        for (axis, name) in self.grid.axes().into_iter().zip(AXIS_NAMES) {
            let _ = writeln!(
                out,
                "# axis {name}: min_rad={} step_rad={} count={}",
                axis.min, axis.step, axis.count
            );
        }
        out.push_str(&self.csv_header());
        out.push('\n');
        // Formatting the shortest round-trip decimals is most of the cost (0.3 s of CPU for
        // Table 1's 9,975 rows): chunks of rows in parallel, joined in order (the same text).
        let chunks: Vec<String> = self
            .poses
            .par_chunks(CSV_CHUNK_POSES)
            .enumerate()
            .map(|(chunk, poses)| {
                let mut text = String::with_capacity(1200 * poses.len());
                for (offset, pose) in poses.iter().enumerate() {
                    self.push_csv_row(&mut text, chunk * CSV_CHUNK_POSES + offset, pose);
                }
                text
            })
            .collect();
        for chunk in &chunks {
            out.push_str(chunk);
        }
        out
    }

    /// Pose `index`'s row of [`TorqueTable::to_csv`], line break included.
    fn push_csv_row(&self, out: &mut String, index: usize, pose: &PoseRecord) {
        for key in self.grid.point(index) {
            let _ = write!(out, "{:.9},", rad_to_deg(key));
        }
        out.push_str(pose.status.as_str());
        let forces = pose.contact_forces_n.iter().flatten();
        for &value in pose.torques_nm.iter().chain(&pose.angles_rad).chain(forces) {
            out.push(',');
            push_number(out, value);
        }
        out.push(',');
        out.push_str(&pose.limit_violations.join(";"));
        out.push('\n');
    }

    /// Reads a CSV table file (see [`TorqueTable::from_csv`]).
    pub fn read_csv(path: &Path) -> Result<Self> {
        let text = crate::io::read_text(path)?;
        Self::from_csv(&text, &path.display().to_string())
    }

    /// Parses CSV text; `file` names the source in errors, which give the line and the field.
    pub fn from_csv(text: &str, file: &str) -> Result<Self> {
        let error = |line: usize, message: String| Error::FileFormat {
            path: file.to_string(),
            line,
            message,
        };
        let mut source = "unknown".to_string();
        let mut axes: [Option<GridAxis>; 3] = [None; 3];
        let mut lines = text
            .trim_start_matches('\u{feff}')
            .lines()
            .enumerate()
            .map(|(i, l)| (i + 1, l.trim_end_matches('\r')));
        // Comments, then the header.
        let (header_line, header) = loop {
            let Some((number, line)) = lines.next() else {
                return Err(error(0, "no header line (the file is empty)".into()));
            };
            let Some(comment) = line.strip_prefix('#') else {
                break (number, line);
            };
            let comment = comment.trim();
            if let Some(value) = comment.strip_prefix("source:") {
                source = value.trim().to_string();
            } else if let Some(rest) = comment.strip_prefix("axis ") {
                let (slot, axis) = parse_axis_comment(rest).map_err(|m| error(number, m))?;
                axes[slot] = Some(axis);
            }
        };
        let layout = parse_header(header).map_err(|m| error(header_line, m))?;
        let mut rows: Vec<(usize, [f64; 3], PoseRecord)> = Vec::new();
        for (number, line) in lines {
            if line.trim().is_empty() {
                continue;
            }
            let row = parse_row(line, &layout).map_err(|m| error(number, m))?;
            rows.push((number, row.0, row.1));
        }
        let last_line = rows.last().map_or(header_line, |r| r.0);
        let grid = match axes {
            [Some(t3), Some(t4), Some(a)] => Grid3::new(t3, t4, a),
            _ => {
                let mut inferred = [GridAxis::new("x", 0.0, 1.0, 1)?; 3];
                for (slot, axis) in inferred.iter_mut().enumerate() {
                    let keys: Vec<f64> = rows.iter().map(|r| r.1[slot]).collect();
                    *axis = infer_axis(KEY_COLUMNS[slot], &keys, 1e-6)
                        .map_err(|m| error(header_line, format!("inferring the grid: {m}")))?;
                }
                Grid3::new(inferred[0], inferred[1], inferred[2])
            }
        };
        let mut slots: Vec<Option<(usize, PoseRecord)>> = vec![None; grid.len()];
        for (number, key, pose) in rows {
            let index = grid.find(key, KEY_TOLERANCE_RAD).ok_or_else(|| {
                error(
                    number,
                    format!("key {} is not a grid point", describe_key(key)),
                )
            })?;
            if let Some((earlier, _)) = &slots[index] {
                return Err(error(
                    number,
                    format!(
                        "duplicate grid point {} (first on line {earlier})",
                        describe_key(key)
                    ),
                ));
            }
            slots[index] = Some((number, pose));
        }
        let present = slots.iter().filter(|s| s.is_some()).count();
        let mut poses = Vec::with_capacity(grid.len());
        for (index, slot) in slots.into_iter().enumerate() {
            match slot {
                Some((_, pose)) => poses.push(pose),
                None => {
                    return Err(error(
                        last_line + 1,
                        format!(
                            "truncated or incomplete: {present} of {} grid points present; \
                             the first missing is {}",
                            grid.len(),
                            describe_key(grid.point(index))
                        ),
                    ));
                }
            }
        }
        TorqueTable::new(
            grid,
            source,
            layout.torque_names,
            layout.angle_names,
            layout.contact_names,
            poses,
        )
        .map_err(|e| error(0, format!("inconsistent table: {e}")))
    }
}

/// `theta3_deg=.. theta4_deg=.. alpha_deg=..` for messages.
pub(crate) fn describe_key(key: [f64; 3]) -> String {
    format!(
        "(theta3_deg={}, theta4_deg={}, alpha_deg={})",
        rad_to_deg(key[0]),
        rad_to_deg(key[1]),
        rad_to_deg(key[2])
    )
}

/// `theta3: min_rad=.. step_rad=.. count=..` -> (axis slot, axis).
fn parse_axis_comment(text: &str) -> std::result::Result<(usize, GridAxis), String> {
    let (name, fields) = text
        .split_once(':')
        .ok_or_else(|| format!("axis comment '{text}' has no ':'"))?;
    let slot = AXIS_NAMES
        .iter()
        .position(|n| *n == name.trim())
        .ok_or_else(|| format!("axis comment names unknown axis '{}'", name.trim()))?;
    let mut values = [None::<&str>; 3];
    for field in fields.split_whitespace() {
        let (key, value) = field
            .split_once('=')
            .ok_or_else(|| format!("axis comment field '{field}' is not key=value"))?;
        let position = ["min_rad", "step_rad", "count"]
            .iter()
            .position(|k| *k == key)
            .ok_or_else(|| format!("axis comment has unknown field '{key}'"))?;
        values[position] = Some(value);
    }
    let [Some(min), Some(step), Some(count)] = values else {
        return Err(format!(
            "axis comment '{text}' needs min_rad, step_rad and count"
        ));
    };
    let number = |field: &str, v: &str| {
        v.parse::<f64>()
            .map_err(|_| format!("axis {} {field} = '{v}' is not a number", AXIS_NAMES[slot]))
    };
    let count = count
        .parse::<usize>()
        .map_err(|_| format!("axis {} count = '{count}' is not a count", AXIS_NAMES[slot]))?;
    let axis = GridAxis::new(
        AXIS_NAMES[slot],
        number("min_rad", min)?,
        number("step_rad", step)?,
        count,
    )
    .map_err(|e| e.to_string())?;
    Ok((slot, axis))
}

/// The column layout read from a header.
struct Layout {
    torque_names: Vec<String>,
    angle_names: Vec<String>,
    contact_names: Vec<String>,
    columns: Vec<String>,
}

fn parse_header(header: &str) -> std::result::Result<Layout, String> {
    let columns: Vec<String> = header.split(',').map(|c| c.trim().to_string()).collect();
    let expected_keys = [KEY_COLUMNS[0], KEY_COLUMNS[1], KEY_COLUMNS[2], "status"];
    for (i, expected) in expected_keys.iter().enumerate() {
        match columns.get(i) {
            Some(c) if c == expected => {}
            other => {
                return Err(format!(
                    "header column {} is '{}', expected '{expected}'",
                    i + 1,
                    other.map_or("", |s| s.as_str())
                ));
            }
        }
    }
    let mut layout = Layout {
        torque_names: Vec::new(),
        angle_names: Vec::new(),
        contact_names: Vec::new(),
        columns: columns.clone(),
    };
    let mut i = 4;
    while let Some(name) = columns.get(i).and_then(|c| c.strip_suffix("_nm")) {
        layout.torque_names.push(name.to_string());
        i += 1;
    }
    while let Some(name) = columns.get(i).and_then(|c| c.strip_suffix("_rad")) {
        layout.angle_names.push(name.to_string());
        i += 1;
    }
    while let Some(name) = columns.get(i).and_then(|c| c.strip_suffix("_fx_n")) {
        for (offset, axis) in [(1, "fy"), (2, "fz")] {
            let expected = format!("{name}_{axis}_n");
            if columns.get(i + offset) != Some(&expected) {
                return Err(format!(
                    "header column {} is '{}', expected '{expected}'",
                    i + offset + 1,
                    columns.get(i + offset).map_or("", |s| s.as_str())
                ));
            }
        }
        layout.contact_names.push(name.to_string());
        i += 3;
    }
    match columns.get(i) {
        Some(c) if c == "limit_violations" && i + 1 == columns.len() => Ok(layout),
        Some(c) => Err(format!(
            "header column {} is '{c}': expected <joint>_nm, <joint>_rad, <contact>_fx_n \
             (in that order) or a final limit_violations",
            i + 1
        )),
        None => Err("header has no final limit_violations column".into()),
    }
}

fn parse_row(line: &str, layout: &Layout) -> std::result::Result<([f64; 3], PoseRecord), String> {
    let fields: Vec<&str> = line.split(',').collect();
    if fields.len() != layout.columns.len() {
        return Err(format!(
            "expected {} columns, found {}",
            layout.columns.len(),
            fields.len()
        ));
    }
    let number = |i: usize| -> std::result::Result<f64, String> {
        let text = fields[i].trim();
        text.parse::<f64>()
            .map_err(|_| format!("{} = '{text}' is not a number", layout.columns[i]))
    };
    let mut key = [0.0; 3];
    for (slot, value) in key.iter_mut().enumerate() {
        let degrees = number(slot)?;
        if !degrees.is_finite() {
            return Err(format!(
                "{} = {degrees} is not a finite key",
                KEY_COLUMNS[slot]
            ));
        }
        *value = deg_to_rad(degrees);
    }
    let status = fields[3].trim().parse::<PoseStatus>().map_err(|_| {
        format!(
            "status = '{}' is not one of {:?}",
            fields[3].trim(),
            ALL_WORDS
        )
    })?;
    let nt = layout.torque_names.len();
    let na = layout.angle_names.len();
    let mut column = 4;
    let mut take = |count: usize| -> std::result::Result<Vec<f64>, String> {
        let values = (column..column + count).map(&number).collect();
        column += count;
        values
    };
    let torques_nm = take(nt)?;
    let angles_rad = take(na)?;
    let forces = take(3 * layout.contact_names.len())?;
    let contact_forces_n = forces.chunks_exact(3).map(|f| [f[0], f[1], f[2]]).collect();
    let limit_violations = fields[fields.len() - 1]
        .split(';')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(str::to_string)
        .collect();
    Ok((
        key,
        PoseRecord {
            status,
            torques_nm,
            angles_rad,
            contact_forces_n,
            limit_violations,
        },
    ))
}

const ALL_WORDS: [&str; 4] = ["ok", "infeasible", "unreachable", "missing"];

#[cfg(test)]
mod tests {
    use super::*;
    use crate::statics::table::tests::sample_table;

    fn assert_same_numbers(a: &[f64], b: &[f64]) {
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(b) {
            assert!(
                x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()),
                "{x} vs {y}"
            );
        }
    }

    fn temp_dir(tag: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("crawlgait-csv-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn csv_round_trip_through_a_file() {
        let table = sample_table(true);
        let dir = temp_dir("roundtrip");
        let path = dir.join("table.csv");
        table.write_csv(&path).unwrap();
        let back = TorqueTable::load(&path).unwrap();
        assert_eq!(back.grid, table.grid);
        assert_eq!(back.source, table.source);
        assert_eq!(back.torque_names, table.torque_names);
        assert_eq!(back.angle_names, table.angle_names);
        assert_eq!(back.contact_names, table.contact_names);
        for (a, b) in table.poses.iter().zip(&back.poses) {
            assert_eq!(a.status, b.status);
            assert_eq!(a.limit_violations, b.limit_violations);
            assert_same_numbers(&a.torques_nm, &b.torques_nm);
            assert_same_numbers(&a.angles_rad, &b.angles_rad);
            let fa: Vec<f64> = a.contact_forces_n.iter().flatten().copied().collect();
            let fb: Vec<f64> = b.contact_forces_n.iter().flatten().copied().collect();
            assert_same_numbers(&fa, &fb);
        }
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains(
            "theta3_deg,theta4_deg,alpha_deg,status,RAnklePitch_nm,RKneePitch_nm,RHipPitch_nm,\
             RKneePitch_rad,RShoulderPitch_rad,RToe_fx_n,RToe_fy_n,RToe_fz_n,limit_violations\n"
        ));
        assert!(text.contains(",infeasible,nan,nan,nan,"), "{text}");
        assert!(text.contains(",RKneePitch;torque\n"));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn csv_without_axis_comments_infers_the_grid_and_accepts_any_row_order() {
        let table = sample_table(false);
        let text = table.to_csv();
        let mut lines: Vec<&str> = text.lines().filter(|l| !l.starts_with('#')).collect();
        lines[1..].reverse();
        let back = TorqueTable::from_csv(&lines.join("\n"), "mem.csv").unwrap();
        assert_eq!(back.grid.len(), table.grid.len());
        approx::assert_abs_diff_eq!(back.grid.alpha.step, table.grid.alpha.step, epsilon = 1e-9);
        assert_same_numbers(&back.poses[7].torques_nm, &table.poses[7].torques_nm);
        assert_eq!(back.source, "unknown");
    }

    /// Applies `edit` to the CSV lines of the sample table and returns the reader's error text.
    fn error_after(edit: impl FnOnce(&mut Vec<String>)) -> String {
        let mut lines: Vec<String> = sample_table(true)
            .to_csv()
            .lines()
            .map(String::from)
            .collect();
        edit(&mut lines);
        let dir = temp_dir("errors");
        let path = dir.join(format!("bad-{}.csv", lines.len()));
        std::fs::write(&path, lines.join("\n")).unwrap();
        let message = TorqueTable::read_csv(&path).unwrap_err().to_string();
        assert!(message.contains("bad-"), "names the file: {message}");
        message
    }

    // Line numbers: 5 comment lines, header on line 6, the first data row on line 7.
    #[test]
    fn missing_file_is_an_io_error_naming_it() {
        let err = TorqueTable::load(Path::new("/nonexistent/table.csv")).unwrap_err();
        assert!(matches!(err, Error::Io { .. }) && err.to_string().contains("table.csv"));
    }

    #[test]
    fn truncated_file_names_the_first_missing_point() {
        let message = error_after(|lines| lines.truncate(50));
        assert!(
            message.contains(":51:") && message.contains("44 of 120"),
            "{message}"
        );
    }

    #[test]
    fn wrong_column_count_names_the_line() {
        let message = error_after(|lines| lines[9].push_str(",extra"));
        assert!(
            message.contains(":10:") && message.contains("found 14"),
            "{message}"
        );
    }

    #[test]
    fn header_mismatch_names_the_column() {
        let message =
            error_after(|lines| lines[5] = lines[5].replacen("theta3_deg", "theta3_rad", 1));
        assert!(
            message.contains(":6:") && message.contains("theta3_rad"),
            "{message}"
        );
        let message =
            error_after(|lines| lines[5] = lines[5].replacen("RToe_fy_n", "RToe_fq_n", 1));
        assert!(
            message.contains("RToe_fq_n") && message.contains("RToe_fy_n"),
            "{message}"
        );
    }

    #[test]
    fn nan_key_names_the_field() {
        let message = error_after(|lines| {
            let mut fields: Vec<String> = lines[7].split(',').map(String::from).collect();
            fields[0] = "nan".into();
            lines[7] = fields.join(",");
        });
        assert!(
            message.contains(":8:") && message.contains("theta3_deg = NaN"),
            "{message}"
        );
    }

    #[test]
    fn unparsable_value_names_field_and_value() {
        let message = error_after(|lines| {
            let mut fields: Vec<String> = lines[8].split(',').map(String::from).collect();
            fields[5] = "1.2.3".into();
            lines[8] = fields.join(",");
        });
        assert!(
            message.contains(":9:") && message.contains("RKneePitch_nm = '1.2.3'"),
            "{message}"
        );
        let message = error_after(|lines| lines[8] = lines[8].replacen(",ok,", ",fine,", 1));
        assert!(
            message.contains(":9:") && message.contains("'fine'"),
            "{message}"
        );
    }

    #[test]
    fn duplicate_row_names_both_lines() {
        let message = error_after(|lines| lines[10] = lines[9].clone());
        assert!(
            message.contains(":11:") && message.contains("line 10"),
            "{message}"
        );
    }

    #[test]
    fn number_format_is_shortest_round_trip() {
        for x in [0.1, -1.0 / 3.0, 1e-20, 6.02e23, 0.0, -0.0, 12345.678] {
            assert_eq!(
                format_number(x).parse::<f64>().unwrap().to_bits(),
                x.to_bits()
            );
        }
        assert_eq!(format_number(f64::NAN), "nan");
        assert_eq!(format_number(f64::NEG_INFINITY), "-inf");
    }
}
