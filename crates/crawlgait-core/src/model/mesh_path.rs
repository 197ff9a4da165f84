//! Where a URDF's mesh references point (`package://`, `model://`, `file://`, relative).

use std::path::{Path, PathBuf};

/// Where a URDF mesh reference points: `package://NAME/rest` (also Gazebo's `model://`) in a
/// folder called NAME among the URDF folder's ancestors, a folder NAME inside one of them, or
/// NAME inside a `ROS_PACKAGE_PATH` entry; `file://` absolute; anything else relative to the URDF
/// folder. The error says where it looked.
pub fn resolve_mesh_path(
    filename: &str,
    folder: Option<&Path>,
) -> std::result::Result<PathBuf, String> {
    let package = filename
        .strip_prefix("package://")
        .or_else(|| filename.strip_prefix("model://"));
    if let Some(rest) = package {
        let (name, inner) = rest.split_once('/').unwrap_or((rest, ""));
        let mut candidates: Vec<PathBuf> = Vec::new();
        if let Some(folder) = folder {
            let absolute = std::fs::canonicalize(folder).unwrap_or_else(|_| folder.to_path_buf());
            for ancestor in absolute.ancestors() {
                if ancestor.file_name().is_some_and(|n| n == name) {
                    candidates.push(ancestor.join(inner));
                }
                candidates.push(ancestor.join(name).join(inner));
            }
        }
        if let Some(paths) = std::env::var_os("ROS_PACKAGE_PATH") {
            for entry in std::env::split_paths(&paths) {
                candidates.push(entry.join(name).join(inner));
            }
        }
        return candidates.into_iter().find(|c| c.is_file()).ok_or_else(|| {
            format!(
                "no folder '{name}' among the URDF folder's ancestors, inside them, or in \
                     ROS_PACKAGE_PATH has it"
            )
        });
    }
    let path = match filename.strip_prefix("file://") {
        Some(absolute) => PathBuf::from(absolute),
        None => match folder {
            Some(folder) => folder.join(filename),
            None => PathBuf::from(filename),
        },
    };
    if path.is_file() {
        Ok(path)
    } else {
        Err(format!("looked for {}", path.display()))
    }
}
