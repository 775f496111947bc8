//! Mesh file readers: Wavefront OBJ and Stanford PLY.
//!
//! Both readers take the whole file as bytes, refuse files over [`MeshLimits`], check every
//! declared count against the bytes that remain before allocating, range-check every
//! index, and report the line (OBJ) or element and property (PLY) of the first problem.
//! Neither panics on malformed input.
//!
//! Written here rather than taken from `tobj` / `ply-rs`: those allocate from declared
//! counts without checking them against the file size, do not report PLY errors by
//! element/property, and would need a second pass to produce a validated
//! [`TriangleMesh`] anyway; the two formats are small enough to read directly.

mod obj;
mod ply;

use std::path::Path;

pub use obj::read_obj;
pub use ply::read_ply;

use crate::geometry::{GeometryError, TriangleMesh};

/// Upper bounds on what a mesh file may make the reader allocate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MeshLimits {
    /// Largest file accepted, bytes.
    pub max_file_bytes: u64,
    /// Most vertices.
    pub max_vertices: usize,
    /// Most triangles (after fan triangulation).
    pub max_triangles: usize,
}

impl Default for MeshLimits {
    /// 2 GiB, 2²⁸ vertices, 2²⁸ triangles.
    fn default() -> Self {
        Self {
            max_file_bytes: 2 << 30,
            max_vertices: 1 << 28,
            max_triangles: 1 << 28,
        }
    }
}

/// Errors reading a mesh file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MeshIoError {
    /// The file could not be read.
    #[error("{path}: {message}")]
    Io {
        /// The path.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// The path is missing, not a regular file, or too large to read (the message leaves
    /// out the path, which the caller names).
    #[error("{0}")]
    File(String),
    /// The file extension is neither `.obj` nor `.ply`.
    #[error("{path}: unknown mesh format (expected .obj or .ply)")]
    UnknownFormat {
        /// The path.
        path: String,
    },
    /// The file or a count in it exceeds [`MeshLimits`].
    #[error("{what}: {count} exceeds the limit of {limit}")]
    Limit {
        /// What is too large.
        what: String,
        /// Its size.
        count: u64,
        /// The limit.
        limit: u64,
    },
    /// A malformed OBJ line.
    #[error("OBJ line {line}: {message}")]
    Obj {
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// A malformed PLY header or body.
    #[error("PLY {context}: {message}")]
    Ply {
        /// Where: `header line 3`, `element face 17, property vertex_indices`, …
        context: String,
        /// What is wrong.
        message: String,
    },
    /// The data read does not make a valid mesh.
    #[error(transparent)]
    Geometry(#[from] GeometryError),
}

/// Reads an `.obj` or `.ply` file (by extension, case-insensitive) within `limits`.
pub fn load_mesh(path: &Path, limits: &MeshLimits) -> Result<TriangleMesh, MeshIoError> {
    let io = |e: std::io::Error| MeshIoError::Io {
        path: path.display().to_string(),
        message: e.to_string(),
    };
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    if !matches!(ext.as_deref(), Some("obj" | "ply")) {
        return Err(MeshIoError::UnknownFormat {
            path: path.display().to_string(),
        });
    }
    // Only a regular file, and no more of it than the limit: a link to /dev/zero or a FIFO
    // must not hang or grow without bound.
    let len = heliodon_fs::check_regular(path)
        .map_err(|e| MeshIoError::File(e.reason()))?
        .len();
    if len > limits.max_file_bytes {
        return Err(MeshIoError::Limit {
            what: format!("{} bytes", path.display()),
            count: len,
            limit: limits.max_file_bytes,
        });
    }
    let bytes = heliodon_fs::read(path, limits.max_file_bytes).map_err(|e| match e {
        heliodon_fs::FsError::Io { source, .. } => io(source),
        other => MeshIoError::File(other.reason()),
    })?;
    if ext.as_deref() == Some("obj") {
        read_obj(&bytes, limits)
    } else {
        read_ply(&bytes, limits)
    }
}

fn check_limit(what: &str, count: u64, limit: usize) -> Result<(), MeshIoError> {
    if count > limit as u64 {
        return Err(MeshIoError::Limit {
            what: what.to_string(),
            count,
            limit: limit as u64,
        });
    }
    Ok(())
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The shared test meshes (see /work/shared/data/LICENSES.txt); tests skip when absent.
    pub(crate) fn shared_mesh(name: &str) -> Option<std::path::PathBuf> {
        let p = Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../../shared/data/meshes"
        ))
        .join(name);
        if !p.exists() {
            eprintln!("skipping: {} not found", p.display());
        }
        p.exists().then_some(p)
    }

    #[test]
    fn bunny_obj() {
        let Some(p) = shared_mesh("bunny.obj") else {
            return;
        };
        let m = load_mesh(&p, &MeshLimits::default()).unwrap();
        // Counts from the file's own header comment.
        assert_eq!(m.positions().len(), 1839);
        assert_eq!(m.triangle_count(), 3674);
        // First vertex line of the file: "v 1.301895 0.122622 2.550061".
        assert_eq!(m.positions()[0].to_array(), [1.301895, 0.122622, 2.550061]);
    }

    #[test]
    fn bunny_ply() {
        let Some(p) = shared_mesh("bunny_100k.ply") else {
            return;
        };
        let m = load_mesh(&p, &MeshLimits::default()).unwrap();
        // Counts from the file's header ("element vertex 50000", "element face 99785", all
        // triangles).
        assert_eq!(m.positions().len(), 50000);
        assert_eq!(m.triangle_count(), 99785);
        assert!(m.normals().iter().all(|n| (n.length() - 1.0).abs() < 1e-4));
    }

    #[test]
    fn load_errors() {
        let lim = MeshLimits::default();
        assert!(matches!(
            load_mesh(Path::new("x.stl"), &lim),
            Err(MeshIoError::UnknownFormat { .. })
        ));
        assert_eq!(
            load_mesh(Path::new("/nonexistent/x.obj"), &lim),
            Err(MeshIoError::File("no such file".into()))
        );
        // A link to an endless device is refused before a byte is read.
        #[cfg(unix)]
        {
            let dir = tempfile::tempdir().unwrap();
            let link = dir.path().join("zero.ply");
            std::os::unix::fs::symlink("/dev/zero", &link).unwrap();
            let err = load_mesh(&link, &lim).unwrap_err();
            assert!(err.to_string().contains("character device"), "{err}");
        }
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.OBJ");
        std::fs::write(&p, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
        assert_eq!(load_mesh(&p, &lim).unwrap().triangle_count(), 1);
        let small = MeshLimits {
            max_file_bytes: 10,
            ..lim
        };
        assert!(matches!(
            load_mesh(&p, &small),
            Err(MeshIoError::Limit { count: 32, .. })
        ));
    }
}
