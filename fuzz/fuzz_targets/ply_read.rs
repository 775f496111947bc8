//! Fuzzes the PLY mesh reader: any bytes must give a mesh or an error, never a panic, a
//! hang or an allocation beyond the limits.
#![no_main]

use heliodon_render::mesh_io::{read_ply, MeshLimits};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    // 1 M vertices and triangles, 64 MiB: well below libFuzzer's 2 GB RSS limit.
    let limits = MeshLimits {
        max_file_bytes: 64 << 20,
        max_vertices: 1 << 20,
        max_triangles: 1 << 20,
    };
    let _ = read_ply(data, &limits);
});
