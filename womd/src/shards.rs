//! Expands the file arguments a user gives into a sorted, deduplicated list of files.
//!
//! Each spec is a file, a directory (its regular files, not recursive, leaving out hidden
//! files and [`SIDE_FILE_EXTENSIONS`]: the config, labels, figures and reports that
//! `orchestrator synth` and users keep beside the records), a glob pattern
//! (`dir/training.tfrecord-*`), or a WOMD shard spec `name@N`, which means
//! `name-00000-of-0000N` … `name-0000(N-1)-of-0000N` (five digits, as WOMD names them).
//! A file named directly or matched by a glob is always taken.

use std::path::{Path, PathBuf};

use crate::error::{Result, WomdError};

/// Largest `N` accepted in `name@N` (WOMD's largest split has 1000 shards).
pub const MAX_SHARDS: usize = 1_000_000;

/// Extensions of the files a directory spec leaves out: never records (WOMD's shards and
/// the generator's have no extension, or `.tfrecord`).
pub const SIDE_FILE_EXTENSIONS: [&str; 8] =
    ["yaml", "yml", "json", "csv", "md", "txt", "png", "log"];

/// Whether a directory spec leaves `path` out: hidden, or a side file by its extension.
fn is_side_file(path: &Path) -> bool {
    let hidden = path
        .file_name()
        .and_then(|n| n.to_str())
        .is_some_and(|n| n.starts_with('.'));
    let side = path
        .extension()
        .and_then(|e| e.to_str())
        .is_some_and(|e| SIDE_FILE_EXTENSIONS.contains(&e.to_ascii_lowercase().as_str()));
    hidden || side
}

/// Expands `specs` into files, sorted and deduplicated; a spec that matches nothing is an error.
pub fn expand_paths<S: AsRef<str>>(specs: &[S]) -> Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for spec in specs {
        out.extend(expand_one(spec.as_ref())?);
    }
    out.sort();
    out.dedup();
    Ok(out)
}

fn expand_one(spec: &str) -> Result<Vec<PathBuf>> {
    let path = Path::new(spec);
    let io = |source| WomdError::Io {
        path: path.to_path_buf(),
        source,
    };
    if path.is_file() {
        return Ok(vec![path.to_path_buf()]);
    }
    if path.is_dir() {
        let (mut files, mut side) = (Vec::new(), 0usize);
        for entry in std::fs::read_dir(path).map_err(io)? {
            let entry = entry.map_err(io)?;
            // Follows symlinks, so a linked shard counts as a regular file.
            if entry.path().is_file() {
                if is_side_file(&entry.path()) {
                    side += 1;
                } else {
                    files.push(entry.path());
                }
            }
        }
        if files.is_empty() {
            let detail = match side {
                0 => "directory has no regular files".to_string(),
                n => format!("directory has only {n} hidden or side files (.yaml, .csv, …)"),
            };
            return Err(no_match(spec, &detail));
        }
        files.sort();
        return Ok(files);
    }
    if let Some(files) = shard_spec(spec) {
        let files = files?;
        if let Some(missing) = files.iter().find(|f| !f.is_file()) {
            return Err(no_match(
                spec,
                &format!("shard {} does not exist", missing.display()),
            ));
        }
        return Ok(files);
    }
    if spec.contains(['*', '?', '[']) {
        let paths = glob::glob(spec).map_err(|source| WomdError::BadPattern {
            spec: spec.to_string(),
            source,
        })?;
        let mut files = Vec::new();
        for p in paths {
            let p = p.map_err(|e| WomdError::Io {
                path: e.path().to_path_buf(),
                source: std::io::Error::new(e.error().kind(), e.error().to_string()),
            })?;
            if p.is_file() {
                files.push(p);
            }
        }
        if files.is_empty() {
            return Err(no_match(spec, "glob matched no regular file"));
        }
        return Ok(files);
    }
    Err(no_match(spec, "no such file or directory"))
}

/// `name@N` → the N shard names, or `None` when `spec` is not of that form.
fn shard_spec(spec: &str) -> Option<Result<Vec<PathBuf>>> {
    let (name, count) = spec.rsplit_once('@')?;
    if name.is_empty() || count.is_empty() || !count.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    let n: usize = match count.parse() {
        Ok(n) if n > 0 && n <= MAX_SHARDS => n,
        _ => {
            return Some(Err(no_match(
                spec,
                &format!("shard count must be an integer in 1..={MAX_SHARDS}"),
            )))
        }
    };
    let width = count.len().max(5);
    Some(Ok((0..n)
        .map(|i| PathBuf::from(format!("{name}-{i:0width$}-of-{n:0width$}")))
        .collect()))
}

fn no_match(spec: &str, detail: &str) -> WomdError {
    WomdError::NoMatch {
        spec: spec.to_string(),
        detail: detail.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("womd-shards-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn expands_dirs_globs_and_shard_specs_sorted_and_deduplicated() {
        let d = scratch("all");
        for i in [2, 0, 1] {
            std::fs::write(d.join(format!("train.tfrecord-{i:05}-of-00003")), b"").unwrap();
        }
        std::fs::create_dir(d.join("sub")).unwrap();
        // What `orchestrator synth` writes beside its shards, and a hidden file.
        for side in [
            "config.yaml",
            "events.csv",
            "summary.json",
            "report.txt",
            "a.PNG",
            ".lock",
        ] {
            std::fs::write(d.join(side), b"").unwrap();
        }
        let base = d.join("train.tfrecord").display().to_string();
        let want: Vec<PathBuf> = (0..3)
            .map(|i| d.join(format!("train.tfrecord-{i:05}-of-00003")))
            .collect();

        assert_eq!(expand_paths(&[format!("{base}@3")]).unwrap(), want);
        assert_eq!(expand_paths(&[d.display().to_string()]).unwrap(), want);
        assert_eq!(expand_paths(&[format!("{base}-*-of-00003")]).unwrap(), want);
        let mixed = [
            want[2].display().to_string(),
            format!("{base}@3"),
            d.display().to_string(),
        ];
        assert_eq!(expand_paths(&mixed).unwrap(), want);
        // Named directly, a side file is taken (and the reader then says what it holds).
        let named = d.join("events.csv");
        assert_eq!(
            expand_paths(&[named.display().to_string()]).unwrap(),
            [named]
        );
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn nothing_matched_is_an_error() {
        let d = scratch("none");
        let base = d.join("x.tfrecord").display().to_string();
        for spec in [
            format!("{base}@4"),
            format!("{base}@99999999999"),
            format!("{base}-*"),
            base.clone(),
            d.display().to_string(),
        ] {
            if spec == d.display().to_string() {
                std::fs::write(d.join("config.yaml"), b"").unwrap();
            }
            let e = expand_paths(std::slice::from_ref(&spec)).unwrap_err();
            assert!(matches!(e, WomdError::NoMatch { .. }), "{spec}: {e}");
            assert!(e.to_string().contains(&spec));
        }
        let _ = std::fs::remove_dir_all(&d);
    }
}
