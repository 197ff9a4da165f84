//! The compact binary form of a [`TorqueTable`], which loads back bit-exactly.
//!
//! Layout (all integers and floats little-endian; `N` = grid points, `nt`, `na`, `nc` = torque,
//! angle and contact name counts):
//!
//! | bytes | content |
//! | --- | --- |
//! | 8 | magic [`MAGIC`] = `CRWLTQTB` |
//! | 4 | format version, u32 = [`VERSION`] (1) |
//! | 4 | header length `H`, u32 |
//! | H | header: UTF-8 JSON `{"source": s, "torque_names": [..], "angle_names": [..], "contact_names": [..]}` |
//! | 72 | grid: for theta3, theta4, alpha: `min_rad` f64, `step_rad` f64, `count` u64 |
//! | N | statuses, one byte per pose: 0 ok, 1 infeasible, 2 unreachable, 3 missing |
//! | 8 N (nt + na + 3 nc) | per pose in grid order: torques_nm, angles_rad, then fx, fy, fz per contact, f64 |
//! | per pose | limit violations: u32 byte length + UTF-8 names joined by `;` |
//!
//! The file ends exactly there; trailing bytes are an error. Floats (grid included) are stored as
//! raw IEEE-754 bits (never through JSON text), so NaN payloads and signed zeros survive.

use std::path::Path;

use super::{PoseRecord, PoseStatus, TorqueTable};
use crate::statics::grid::{AXIS_NAMES, Grid3, GridAxis};
use crate::{Error, Result};

/// The first 8 bytes of a binary torque table.
pub const MAGIC: [u8; 8] = *b"CRWLTQTB";
/// The binary format version written by this library.
pub const VERSION: u32 = 1;

/// The JSON header of the binary form.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct Header {
    source: String,
    torque_names: Vec<String>,
    angle_names: Vec<String>,
    contact_names: Vec<String>,
}

/// A pose's stored values in file order: torques, angles, then each contact's force.
fn values(pose: &PoseRecord) -> impl Iterator<Item = f64> + '_ {
    let forces = pose.contact_forces_n.iter().flatten();
    pose.torques_nm
        .iter()
        .chain(&pose.angles_rad)
        .chain(forces)
        .copied()
}

/// How many numbers a pose stores.
fn value_count(pose: &PoseRecord) -> usize {
    pose.torques_nm.len() + pose.angles_rad.len() + 3 * pose.contact_forces_n.len()
}

impl TorqueTable {
    /// The numbers per pose the name lists call for.
    fn values_per_pose(&self) -> usize {
        self.torque_names.len() + self.angle_names.len() + 3 * self.contact_names.len()
    }

    /// The bytes before the statuses: magic, version, JSON header and grid (the poses are not
    /// read).
    fn binary_prefix(&self) -> Vec<u8> {
        let header = Header {
            source: self.source.clone(),
            torque_names: self.torque_names.clone(),
            angle_names: self.angle_names.clone(),
            contact_names: self.contact_names.clone(),
        };
        // Serialising plain strings into a Vec cannot fail.
        let header = serde_json::to_vec(&header).unwrap_or_default();
        let mut out = Vec::with_capacity(88 + header.len());
        out.extend_from_slice(&MAGIC);
        out.extend_from_slice(&VERSION.to_le_bytes());
        out.extend_from_slice(&(header.len() as u32).to_le_bytes());
        out.extend_from_slice(&header);
        for axis in self.grid.axes() {
            out.extend_from_slice(&axis.min.to_le_bytes());
            out.extend_from_slice(&axis.step.to_le_bytes());
            out.extend_from_slice(&(axis.count as u64).to_le_bytes());
        }
        out
    }

    /// The table in the binary form (see the module documentation).
    pub fn to_binary(&self) -> Vec<u8> {
        let per_pose = self.values_per_pose();
        let mut out = self.binary_prefix();
        out.reserve(self.poses.len() * (5 + 8 * per_pose));
        out.extend(self.poses.iter().map(|p| status_code(p.status)));
        // The values, pose by pose in parallel (each pose's block has the same size when the
        // table is consistent, as `TorqueTable::new` makes it; serially otherwise).
        let uniform = self.poses.iter().all(|p| value_count(p) == per_pose);
        if uniform && per_pose > 0 {
            use rayon::prelude::*;
            let start = out.len();
            out.resize(start + 8 * per_pose * self.poses.len(), 0);
            out[start..]
                .par_chunks_mut(8 * per_pose)
                .zip(self.poses.par_iter())
                .for_each(|(block, pose)| {
                    for (bytes, value) in block.chunks_exact_mut(8).zip(values(pose)) {
                        bytes.copy_from_slice(&value.to_le_bytes());
                    }
                });
        } else {
            for pose in &self.poses {
                push_values(pose, &mut out);
            }
        }
        out.extend_from_slice(&violations_section(&self.poses));
        out
    }

    /// Reads a binary table file.
    pub fn read_binary(path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|e| Error::io("reading", path, e))?;
        Self::from_binary(&bytes, &path.display().to_string())
    }

    /// Parses the binary form; `file` names the source in errors, which give the byte offset.
    pub fn from_binary(bytes: &[u8], file: &str) -> Result<Self> {
        let mut reader = Reader {
            bytes,
            offset: 0,
            file,
        };
        let magic = reader.take(8, "magic")?;
        if magic != MAGIC {
            return Err(reader.error_at(0, format!("wrong magic {magic:?}, expected {MAGIC:?}")));
        }
        let version = reader.u32("format version")?;
        if version != VERSION {
            return Err(reader.error_at(
                8,
                format!("format version {version} (this reader reads {VERSION})"),
            ));
        }
        let header_len = reader.u32("header length")? as usize;
        let header_offset = reader.offset;
        let header: Header = serde_json::from_slice(reader.take(header_len, "JSON header")?)
            .map_err(|e| reader.error_at(header_offset, format!("JSON header: {e}")))?;
        let mut axes = Vec::with_capacity(3);
        for name in AXIS_NAMES {
            let start = reader.offset;
            let min = reader.f64(&format!("{name} min_rad"))?;
            let step = reader.f64(&format!("{name} step_rad"))?;
            let count = reader.u64(&format!("{name} count"))?;
            let count = usize::try_from(count).map_err(|_| {
                reader.error_at(start + 16, format!("{name} count = {count} is too large"))
            })?;
            let axis = GridAxis::new(name, min, step, count)
                .map_err(|e| reader.error_at(start, format!("grid: {e}")))?;
            axes.push(axis);
        }
        let grid = Grid3::new(axes[0], axes[1], axes[2]);
        let points = axes
            .iter()
            .try_fold(1usize, |n, a| n.checked_mul(a.count))
            .filter(|&n| n <= bytes.len())
            .ok_or_else(|| {
                reader.error_at(
                    reader.offset,
                    "grid has more points than the file has bytes".into(),
                )
            })?;
        let (nt, na, nc) = (
            header.torque_names.len(),
            header.angle_names.len(),
            header.contact_names.len(),
        );
        let status_offset = reader.offset;
        let codes = reader.take(points, "pose statuses")?;
        let mut statuses = Vec::with_capacity(points);
        for (i, &code) in codes.iter().enumerate() {
            let status = *PoseStatus::ALL.get(code as usize).ok_or_else(|| {
                reader.error_at(
                    status_offset + i,
                    format!("pose {i} status code {code} is not 0..=3"),
                )
            })?;
            statuses.push(status);
        }
        let per_pose = nt + na + 3 * nc;
        let needed = points.checked_mul(per_pose).and_then(|n| n.checked_mul(8));
        if needed.is_none_or(|n| n > bytes.len() - reader.offset) {
            return Err(reader.error_at(
                bytes.len(),
                format!("truncated: {points} poses x {per_pose} numbers do not fit in the file"),
            ));
        }
        let mut poses = Vec::with_capacity(points);
        for (i, status) in statuses.into_iter().enumerate() {
            let mut values = Vec::with_capacity(per_pose);
            for _ in 0..per_pose {
                values.push(reader.f64(&format!("pose {i} values"))?);
            }
            let contact_forces_n = values[nt + na..]
                .chunks_exact(3)
                .map(|f| [f[0], f[1], f[2]])
                .collect();
            values.truncate(nt + na);
            let angles_rad = values.split_off(nt);
            poses.push(PoseRecord {
                status,
                torques_nm: values,
                angles_rad,
                contact_forces_n,
                limit_violations: Vec::new(),
            });
        }
        for (i, pose) in poses.iter_mut().enumerate() {
            let length = reader.u32(&format!("pose {i} limit violations length"))? as usize;
            let start = reader.offset;
            let text =
                std::str::from_utf8(reader.take(length, &format!("pose {i} limit violations"))?)
                    .map_err(|_| {
                        reader.error_at(start, format!("pose {i} limit violations are not UTF-8"))
                    })?;
            pose.limit_violations = text
                .split(';')
                .filter(|s| !s.is_empty())
                .map(String::from)
                .collect();
        }
        if reader.offset != bytes.len() {
            return Err(reader.error_at(
                reader.offset,
                format!("{} trailing bytes", bytes.len() - reader.offset),
            ));
        }
        TorqueTable::new(
            grid,
            header.source,
            header.torque_names,
            header.angle_names,
            header.contact_names,
            poses,
        )
        .map_err(|e| reader.error_at(0, format!("inconsistent table: {e}")))
    }
}

fn status_code(status: PoseStatus) -> u8 {
    match status {
        PoseStatus::Ok => 0,
        PoseStatus::Infeasible => 1,
        PoseStatus::Unreachable => 2,
        PoseStatus::Missing => 3,
    }
}

/// Appends a pose's values as little-endian f64.
fn push_values(pose: &PoseRecord, out: &mut Vec<u8>) {
    for value in values(pose) {
        out.extend_from_slice(&value.to_le_bytes());
    }
}

/// The limit-violation section: per pose, a u32 byte length and the names joined by `;`
/// (made in parallel, a thousand poses a piece).
fn violations_section(poses: &[PoseRecord]) -> Vec<u8> {
    use rayon::prelude::*;
    let pieces: Vec<Vec<u8>> = poses
        .par_chunks(1024)
        .map(|chunk| {
            let mut piece = Vec::new();
            push_violations(chunk, &mut piece);
            piece
        })
        .collect();
    pieces.concat()
}

/// Appends the limit violations of `poses` in the section's form.
fn push_violations(poses: &[PoseRecord], out: &mut Vec<u8>) {
    for pose in poses {
        let length: usize = pose.limit_violations.iter().map(String::len).sum::<usize>()
            + pose.limit_violations.len().saturating_sub(1);
        out.extend_from_slice(&(length as u32).to_le_bytes());
        for (i, name) in pose.limit_violations.iter().enumerate() {
            if i > 0 {
                out.push(b';');
            }
            out.extend_from_slice(name.as_bytes());
        }
    }
}

/// Whether [`BinaryTableFile`] can write at an offset on this platform (with `pwrite` on Unix,
/// `seek_write` on Windows); elsewhere a table is written whole once built.
pub(crate) const POSITIONED_WRITES: bool = cfg!(any(unix, windows));

#[cfg(unix)]
fn write_all_at(file: &std::fs::File, bytes: &[u8], offset: u64) -> std::io::Result<()> {
    std::os::unix::fs::FileExt::write_all_at(file, bytes, offset)
}

#[cfg(windows)]
fn write_all_at(file: &std::fs::File, mut bytes: &[u8], mut offset: u64) -> std::io::Result<()> {
    while !bytes.is_empty() {
        let written = std::os::windows::fs::FileExt::seek_write(file, bytes, offset)?;
        if written == 0 {
            return Err(std::io::ErrorKind::WriteZero.into());
        }
        bytes = &bytes[written..];
        offset += written as u64;
    }
    Ok(())
}

#[cfg(not(any(unix, windows)))]
fn write_all_at(_: &std::fs::File, _: &[u8], _: u64) -> std::io::Result<()> {
    Err(std::io::ErrorKind::Unsupported.into())
}

/// A binary table file written while its table is built: the poses' values (the bulk of the
/// file, a fixed size per pose) go to their place from any thread as soon as they are known
/// (best in runs of a few hundred kilobytes: small positioned writes cost the kernel more),
/// and [`BinaryTableFile::finish`] adds the statuses and limit violations, syncs and renames.
/// The file is written under a temporary name next to `path`, removed unless finished, so no
/// half-written table ever has the final name. The finished file is byte for byte
/// [`TorqueTable::to_binary`] of the finished table.
pub(crate) struct BinaryTableFile {
    file: std::fs::File,
    temporary: std::path::PathBuf,
    path: std::path::PathBuf,
    /// The magic, version, header and grid, written at offset 0.
    prefix: Vec<u8>,
    poses: usize,
    per_pose: usize,
    /// How many poses' values were written.
    written: std::sync::atomic::AtomicUsize,
    finished: bool,
}

impl BinaryTableFile {
    /// Starts the file of `layout`'s grid, source and name lists (its poses are not read).
    pub(crate) fn create(path: &Path, layout: &TorqueTable) -> Result<Self> {
        let temporary = crate::io::temporary_sibling(path);
        let file =
            std::fs::File::create(&temporary).map_err(|e| Error::io("creating", &temporary, e))?;
        let this = BinaryTableFile {
            file,
            temporary,
            path: path.to_path_buf(),
            prefix: layout.binary_prefix(),
            poses: layout.grid.len(),
            per_pose: layout.values_per_pose(),
            written: std::sync::atomic::AtomicUsize::new(0),
            finished: false,
        };
        write_all_at(&this.file, &this.prefix, 0)
            .map_err(|e| Error::io("writing", &this.temporary, e))?;
        Ok(this)
    }

    /// Where pose `index`'s values start in the file (the end of the values for the pose
    /// count): after the prefix and one status byte per pose.
    fn values_offset(&self, index: usize) -> u64 {
        (self.prefix.len() + self.poses + 8 * self.per_pose * index) as u64
    }

    /// Appends `pose`'s values to `buffer`, in the file's form, for [`Self::write_values`].
    pub(crate) fn push_pose_values(&self, pose: &PoseRecord, buffer: &mut Vec<u8>) -> Result<()> {
        if value_count(pose) != self.per_pose {
            return Err(Error::Dimension {
                what: format!("pose values in {}", self.temporary.display()),
                expected: self.per_pose,
                actual: value_count(pose),
            });
        }
        push_values(pose, buffer);
        Ok(())
    }

    /// Writes `bytes`, the values of `count` poses from pose `first` on (made by
    /// [`Self::push_pose_values`]), to their place in the file.
    pub(crate) fn write_values(&self, first: usize, count: usize, bytes: &[u8]) -> Result<()> {
        let pose_bytes = 8 * self.per_pose;
        if first + count > self.poses || bytes.len() != count * pose_bytes {
            return Err(Error::Dimension {
                what: format!(
                    "bytes of poses {first}..{} in {} ({} poses)",
                    first + count,
                    self.temporary.display(),
                    self.poses
                ),
                expected: count * pose_bytes,
                actual: bytes.len(),
            });
        }
        write_all_at(&self.file, bytes, self.values_offset(first))
            .map_err(|e| Error::io("writing", &self.temporary, e))?;
        self.written
            .fetch_add(count, std::sync::atomic::Ordering::Relaxed);
        Ok(())
    }

    /// Completes the file with `table`, whose poses' values were all written: the statuses and
    /// limit violations, then sync and rename to the final name.
    pub(crate) fn finish(mut self, table: &TorqueTable) -> Result<()> {
        let written = *self.written.get_mut();
        if table.binary_prefix() != self.prefix || table.poses.len() != self.poses {
            return Err(Error::invalid_parameter(
                "binary table",
                self.path.display(),
                "the finished table's grid or names differ from the file's",
            ));
        }
        if written != self.poses {
            return Err(Error::Dimension {
                what: format!("poses written to {}", self.temporary.display()),
                expected: self.poses,
                actual: written,
            });
        }
        let statuses: Vec<u8> = table.poses.iter().map(|p| status_code(p.status)).collect();
        let violations = violations_section(&table.poses);
        let io = |e| Error::io("writing", &self.temporary, e);
        write_all_at(&self.file, &statuses, self.prefix.len() as u64).map_err(io)?;
        write_all_at(&self.file, &violations, self.values_offset(self.poses)).map_err(io)?;
        self.file
            .sync_all()
            .map_err(|e| Error::io("syncing", &self.temporary, e))?;
        std::fs::rename(&self.temporary, &self.path)
            .map_err(|e| Error::io("renaming", &self.path, e))?;
        self.finished = true;
        Ok(())
    }
}

impl Drop for BinaryTableFile {
    fn drop(&mut self) {
        if !self.finished {
            let _ = std::fs::remove_file(&self.temporary);
        }
    }
}

/// A bounds-checked little-endian cursor whose errors name the file and byte offset.
struct Reader<'a> {
    bytes: &'a [u8],
    offset: usize,
    file: &'a str,
}

impl<'a> Reader<'a> {
    fn error_at(&self, offset: usize, message: String) -> Error {
        Error::FileFormat {
            path: self.file.to_string(),
            line: 0,
            message: format!("byte offset {offset}: {message}"),
        }
    }

    fn take(&mut self, length: usize, field: &str) -> Result<&'a [u8]> {
        let end = self
            .offset
            .checked_add(length)
            .filter(|&e| e <= self.bytes.len());
        let Some(end) = end else {
            return Err(self.error_at(
                self.offset,
                format!(
                    "truncated: {field} needs {length} bytes, {} left",
                    self.bytes.len() - self.offset
                ),
            ));
        };
        let slice = &self.bytes[self.offset..end];
        self.offset = end;
        Ok(slice)
    }

    fn array<const N: usize>(&mut self, field: &str) -> Result<[u8; N]> {
        let mut out = [0u8; N];
        out.copy_from_slice(self.take(N, field)?);
        Ok(out)
    }

    fn u32(&mut self, field: &str) -> Result<u32> {
        Ok(u32::from_le_bytes(self.array(field)?))
    }

    fn u64(&mut self, field: &str) -> Result<u64> {
        Ok(u64::from_le_bytes(self.array(field)?))
    }

    fn f64(&mut self, field: &str) -> Result<f64> {
        Ok(f64::from_le_bytes(self.array(field)?))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::statics::table::tests::sample_table;

    fn bits(pose: &PoseRecord) -> Vec<u64> {
        let forces = pose.contact_forces_n.iter().flatten();
        pose.torques_nm
            .iter()
            .chain(&pose.angles_rad)
            .chain(forces)
            .map(|x| x.to_bits())
            .collect()
    }

    #[test]
    fn binary_round_trip_is_bit_exact() {
        let mut table = sample_table(true);
        table.poses[5].angles_rad[0] = f64::from_bits(0x7ff8_dead_beef_0001); // a NaN payload
        table.poses[6].torques_nm[0] = -0.0;
        let dir = std::env::temp_dir().join(format!("crawlgait-bin-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("table.cgt");
        table.write_binary(&path).unwrap();
        let back = TorqueTable::load(&path).unwrap();
        for (axis, axis_back) in table.grid.axes().into_iter().zip(back.grid.axes()) {
            assert_eq!(axis.min.to_bits(), axis_back.min.to_bits());
            assert_eq!(axis.step.to_bits(), axis_back.step.to_bits());
            assert_eq!(axis.count, axis_back.count);
        }
        assert_eq!(
            (&back.source, &back.torque_names),
            (&table.source, &table.torque_names)
        );
        assert_eq!(
            (&back.angle_names, &back.contact_names),
            (&table.angle_names, &table.contact_names)
        );
        for (a, b) in table.poses.iter().zip(&back.poses) {
            assert_eq!(a.status, b.status);
            assert_eq!(a.limit_violations, b.limit_violations);
            assert_eq!(bits(a), bits(b));
        }
        assert_eq!(back.to_binary(), table.to_binary());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    fn scratch_dir(name: &str) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("crawlgait-{name}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn entries(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn a_file_written_as_built_is_to_binary_byte_for_byte() {
        let mut table = sample_table(true);
        table.poses[2].angles_rad[1] = f64::from_bits(0x7ff8_dead_beef_0002);
        table.poses[7].limit_violations = vec!["LHipPitch".into()];
        let dir = scratch_dir("bin-stream");
        let path = dir.join("table.bin");
        let file = BinaryTableFile::create(&path, &table).unwrap();
        // Runs of poses in any order, from several threads, as the builder writes them.
        let runs: Vec<(usize, usize)> = [(0, 4), (4, 1), (5, 9), (14, 3), (17, usize::MAX)]
            .into_iter()
            .map(|(first, n)| (first, n.min(table.poses.len().saturating_sub(first))))
            .filter(|&(_, n)| n > 0)
            .rev()
            .collect();
        std::thread::scope(|scope| {
            for &(first, count) in &runs {
                let (file, table) = (&file, &table);
                scope.spawn(move || {
                    let mut bytes = Vec::new();
                    for pose in &table.poses[first..first + count] {
                        file.push_pose_values(pose, &mut bytes).unwrap();
                    }
                    file.write_values(first, count, &bytes).unwrap();
                });
            }
        });
        assert!(!path.exists(), "no final name before finish");
        file.finish(&table).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), table.to_binary());
        assert_eq!(entries(&dir), ["table.bin"], "no temporary file left");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn an_unfinished_or_incomplete_file_leaves_nothing() {
        let table = sample_table(false);
        let dir = scratch_dir("bin-unfinished");
        let path = dir.join("table.bin");
        // Dropped before finishing (an error elsewhere in the build).
        let file = BinaryTableFile::create(&path, &table).unwrap();
        let mut bytes = Vec::new();
        file.push_pose_values(&table.poses[0], &mut bytes).unwrap();
        file.write_values(0, 1, &bytes).unwrap();
        drop(file);
        assert!(entries(&dir).is_empty());
        // Finished with poses missing.
        let file = BinaryTableFile::create(&path, &table).unwrap();
        file.write_values(0, 1, &bytes).unwrap();
        let message = file.finish(&table).unwrap_err().to_string();
        assert!(message.contains("poses written"), "{message}");
        assert!(entries(&dir).is_empty());
        // Bytes that are not whole poses, poses past the end, a pose of the wrong size.
        let file = BinaryTableFile::create(&path, &table).unwrap();
        assert!(file.write_values(0, 2, &bytes).is_err());
        assert!(file.write_values(table.poses.len(), 1, &bytes).is_err());
        let mut short = table.poses[0].clone();
        short.angles_rad.pop();
        assert!(file.push_pose_values(&short, &mut Vec::new()).is_err());
        // Finished with a table of other names.
        let mut other = table.clone();
        other.torque_names[0] = "LAnklePitch".into();
        let message = file.finish(&other).unwrap_err().to_string();
        assert!(message.contains("grid or names"), "{message}");
        assert!(entries(&dir).is_empty());
        // A folder that does not exist: refused at once, naming the file.
        let missing = dir.join("no-such-folder").join("table.bin");
        let message = BinaryTableFile::create(&missing, &table)
            .err()
            .unwrap()
            .to_string();
        assert!(message.contains("no-such-folder"), "{message}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    fn error_text(bytes: &[u8]) -> String {
        TorqueTable::from_binary(bytes, "t.cgt")
            .unwrap_err()
            .to_string()
    }

    #[test]
    fn wrong_magic_is_refused() {
        let mut bytes = sample_table(false).to_binary();
        bytes[0] = b'X';
        let message = error_text(&bytes);
        assert!(
            message.contains("t.cgt")
                && message.contains("byte offset 0")
                && message.contains("magic"),
            "{message}"
        );
    }

    #[test]
    fn truncation_anywhere_is_refused_with_an_offset() {
        let bytes = sample_table(true).to_binary();
        for cut in [4, 12, 30, bytes.len() / 2, bytes.len() - 1] {
            let message = error_text(&bytes[..cut]);
            assert!(
                message.contains("byte offset") && message.contains("truncated"),
                "{cut}: {message}"
            );
        }
        let mut longer = bytes.clone();
        longer.push(0);
        assert!(error_text(&longer).contains("trailing"));
    }

    #[test]
    fn bad_version_status_and_grid_are_refused() {
        let bytes = sample_table(false).to_binary();
        let mut v = bytes.clone();
        v[8] = 9;
        assert!(error_text(&v).contains("version 9"));
        let header_len = u32::from_le_bytes([bytes[12], bytes[13], bytes[14], bytes[15]]) as usize;
        let grid_offset = 16 + header_len;
        let mut s = bytes.clone();
        s[grid_offset + 72 + 3] = 7;
        let message = error_text(&s);
        assert!(message.contains("pose 3 status code 7"), "{message}");
        let mut g = bytes;
        g[grid_offset..grid_offset + 8].copy_from_slice(&f64::NAN.to_le_bytes());
        let message = error_text(&g);
        assert!(
            message.contains(&format!("byte offset {grid_offset}")) && message.contains("theta3"),
            "{message}"
        );
    }
}
