//! Ray throughput of the geometry core on the Stanford bunny (3.7k and 100k triangles) and
//! on a hall around the 3.7k one (planks, a space frame of thin struts, a pitched roof of
//! big quads, a lamp post: [`hall`]), beside Mitsuba 3's Embree on the same rays in the
//! same run.
//!
//! `cargo bench -p heliodon-render --bench rays` prints the BVH build time of the 100k
//! bunny, then per scene a table of M rays/s for primary rays (1024² pinhole camera) and
//! random rays (2²⁰, from random points on the bounding sphere to random points inside
//! it), nearest hit and any hit, on the rayon pool's threads (`RAYON_NUM_THREADS`; 2 on the
//! project's machine) and on one; on the pool's threads also in packets of eight consecutive
//! rays (`SceneGeometry::intersect_packet_preliminary`, `intersect_packet`, `occluded_packet`), as Mitsuba hands Embree its
//! rays (`rtcIntersect8` on AVX2).
//!
//! The peer: when a Python with Mitsuba 3 is found (`MITSUBA_PYTHON`, else the venv
//! `bench/mitsuba/.venv` that bench/mitsuba/env.sh makes), the bench starts
//! bench/mitsuba/rays_peer.py, hands it the very same rays (written to a temporary file)
//! and times the two alternately: per ray kind one untimed pass each (Dr.Jit compiles its
//! kernel), then [`ROUNDS`] rounds of heliodon's two passes and one Mitsuba pass; the table
//! shows the medians and their ratio, and the load average before and after. Three queries,
//! each against its like: nearest hit is Mitsuba's `ray_intersect_preliminary` (Embree's t
//! and primitive) against `SceneGeometry::intersect_preliminary` (t, primitive and
//! barycentrics); nearest hit with surface is Mitsuba's `ray_intersect` with the position,
//! normals and uv evaluated against `SceneGeometry::intersect` (hit point and its error
//! bound, normals, uv); any hit is `ray_test` against `SceneGeometry::occluded`. Other
//! invocations (e.g. `cargo test --benches`) return at once without timing.
//!
//! On a loaded machine the timings move by ±30 % from run to run. For comparing two builds
//! of the ray core, `HELIODON_RAYS_CALLGRIND=1` instead traces 65 536 rays of each set once
//! on one thread (every 16th row of primary rays, the first random ones), each set in a function of
//! its own (`callgrind_pass_*`), and exits; under callgrind with a cache model,
//!
//! ```text
//! HELIODON_RAYS_CALLGRIND=1 MITSUBA_PYTHON=none valgrind --tool=callgrind --cache-sim=yes \
//!   --D1=32768,8,64 --LL=524288,8,64 --toggle-collect='*callgrind_pass*' BENCH_BINARY --bench
//! callgrind_annotate --inclusive=yes --show=Ir,D1mr,DLmr callgrind.out.*
//! ```
//!
//! gives instructions and simulated L1 and L2 misses per set, which the load does not change;
//! `HELIODON_RAYS_BATCH=packets` traces the sets in packets of eight instead.
//!
//! The box tests run with the widest instruction set the CPU has
//! ([`heliodon_render::Isa::detect`]: one 256-bit AVX2 test per 8-wide node on most
//! x86-64); `HELIODON_RAYS_ISA=baseline` times the baseline one (two SSE2 halves) instead.

use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, ChildStdout, Command, Stdio};
use std::time::Instant;

use glam::Vec3A;
use heliodon_render::mesh_io::{load_mesh, MeshLimits};
use heliodon_render::{Isa, Ray, SceneGeometry, Shape, TriangleMesh, PACKET_SIZE};
use rayon::prelude::*;

const RES: usize = 1024;
const RANDOM_RAYS: usize = 1 << 20;
/// Timed passes per ray kind and renderer (after one untimed pass); the table shows medians.
const ROUNDS: usize = 5;

/// SplitMix64 (Steele, Lea & Flood 2014).
struct Rng(u64);

impl Rng {
    fn f32(&mut self) -> f32 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 40) as f32 / (1u64 << 24) as f32
    }
    fn in_ball(&mut self) -> Vec3A {
        loop {
            let v = Vec3A::new(self.f32(), self.f32(), self.f32()) * 2.0 - 1.0;
            if v.length_squared() <= 1.0 {
                return v;
            }
        }
    }
}

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn mesh_path(name: &str) -> PathBuf {
    repo_root().join("../shared/data/meshes").join(name)
}

/// Primary ray of pixel (x, y) of a 45° pinhole camera on +z looking at the centre.
fn camera_ray(x: usize, y: usize, centre: Vec3A, radius: f32) -> Ray {
    let eye = centre + Vec3A::new(0.0, 0.0, 2.5 * radius);
    let tan = (22.5f32).to_radians().tan();
    let u = ((x as f32 + 0.5) / RES as f32 * 2.0 - 1.0) * tan;
    let v = (1.0 - (y as f32 + 0.5) / RES as f32 * 2.0) * tan;
    Ray::infinite(eye, Vec3A::new(u, v, -1.0).normalize())
}

fn rate(n: usize, secs: f64) -> f64 {
    n as f64 / secs / 1e6
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .ok()
        .and_then(|s| s.split_whitespace().next().map(str::to_owned))
        .unwrap_or_else(|| "?".into())
}

/// Mitsuba 3 (llvm_ad_rgb, Embree) behind bench/mitsuba/rays_peer.py.
struct Peer {
    child: Child,
    input: ChildStdin,
    output: BufReader<ChildStdout>,
    version: String,
}

impl Peer {
    fn start(threads: usize) -> Option<Self> {
        let python = std::env::var_os("MITSUBA_PYTHON")
            .map(PathBuf::from)
            .unwrap_or_else(|| repo_root().join("bench/mitsuba/.venv/bin/python"));
        if !python.exists() {
            println!(
                "no Mitsuba peer: {} not found (set MITSUBA_PYTHON, or run bench/mitsuba/compare.sh once)",
                python.display()
            );
            return None;
        }
        let mut child = Command::new(&python)
            .arg(repo_root().join("bench/mitsuba/rays_peer.py"))
            .args(["--threads", &threads.to_string()])
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .map_err(|e| println!("no Mitsuba peer: {}: {e}", python.display()))
            .ok()?;
        let input = child.stdin.take()?;
        let output = BufReader::new(child.stdout.take()?);
        let mut peer = Self {
            child,
            input,
            output,
            version: String::new(),
        };
        let ready = peer.read()?;
        let Some(version) = ready.strip_prefix("ready ") else {
            println!("no Mitsuba peer: it said {ready:?}");
            return None;
        };
        peer.version = version.to_owned();
        Some(peer)
    }

    fn read(&mut self) -> Option<String> {
        let mut line = String::new();
        match self.output.read_line(&mut line) {
            Ok(n) if n > 0 => Some(line.trim().to_owned()),
            _ => {
                println!("Mitsuba peer stopped");
                None
            }
        }
    }

    fn ask(&mut self, command: &str) -> Option<String> {
        writeln!(self.input, "{command}").ok()?;
        self.input.flush().ok()?;
        self.read()
    }

    /// Loads `mesh` and `rays` into the peer; returns how many rays Mitsuba finds blocked.
    fn load(&mut self, mesh: &Path, rays: &[Ray], dir: &Path) -> Option<usize> {
        let path = dir.join("rays.f32");
        let bytes: Vec<u8> = rays
            .iter()
            .flat_map(|r| r.origin.to_array().into_iter().chain(r.dir.to_array()))
            .flat_map(f32::to_le_bytes)
            .collect();
        std::fs::write(&path, bytes).ok()?;
        let reply = self.ask(&format!("load {} {}", mesh.display(), path.display()))?;
        let mut words = reply.split_whitespace();
        (words.next() == Some("ok")).then_some(())?;
        let n: usize = words.next()?.parse().ok()?;
        (n == rays.len()).then_some(())?;
        words.next()?.parse().ok()
    }

    /// One timed Mitsuba pass over the loaded rays, seconds.
    fn time(&mut self, kind: Kind) -> Option<f64> {
        let what = match kind {
            Kind::Nearest => "nearest",
            Kind::Surface => "surface",
            Kind::Any => "any",
        };
        self.ask(&format!("time {what}"))?.parse().ok()
    }
}

impl Drop for Peer {
    fn drop(&mut self) {
        let _ = writeln!(self.input, "quit");
        let _ = self.input.flush();
        let _ = self.child.wait();
    }
}

#[derive(Clone, Copy, PartialEq)]
enum Kind {
    /// The nearest hit's distance and primitive.
    Nearest,
    /// The nearest hit with its surface (point, normals, uv).
    Surface,
    /// Whether anything is hit.
    Any,
}

/// How the heliodon passes hand rays to the core.
#[derive(Clone, Copy, PartialEq)]
enum Batch {
    /// One ray a call: `intersect_preliminary` / `intersect` / `occluded`.
    Single,
    /// Eight consecutive rays a call: `intersect_packet_preliminary` / `intersect_packet` /
    /// `occluded_packet`.
    Packets,
}

/// Rays hit, and one timed pass, seconds.
fn heliodon_pass(
    scene: &SceneGeometry,
    rays: &[Ray],
    kind: Kind,
    batch: Batch,
    parallel: bool,
) -> (usize, f64) {
    let test = |chunk: &[Ray]| -> usize {
        match batch {
            Batch::Single => chunk
                .iter()
                .filter(|r| match kind {
                    Kind::Nearest => scene.intersect_preliminary(r).is_some(),
                    Kind::Surface => scene.intersect(r).is_some(),
                    Kind::Any => scene.occluded(r),
                })
                .count(),
            Batch::Packets => chunk
                .chunks_exact(PACKET_SIZE)
                .map(|p| {
                    let p: &[Ray; PACKET_SIZE] = p.try_into().expect("whole packets");
                    match kind {
                        Kind::Nearest => scene
                            .intersect_packet_preliminary(p)
                            .iter()
                            .flatten()
                            .count(),
                        Kind::Surface => scene.intersect_packet(p).iter().flatten().count(),
                        Kind::Any => scene.occluded_packet(p).iter().filter(|&&b| b).count(),
                    }
                })
                .sum(),
        }
    };
    let t = Instant::now();
    let hits = if parallel {
        rays.par_chunks(1024).map(test).sum()
    } else {
        test(rays)
    };
    (hits, t.elapsed().as_secs_f64())
}

/// Rays per set in the callgrind mode.
const CALLGRIND_RAYS: usize = 1 << 16;

/// One function per ray set, so callgrind reports each set apart (the name stops the linker
/// from folding the identical bodies into one).
macro_rules! callgrind_passes {
    ($($name:ident),*) => {$(
        #[inline(never)]
        fn $name(scene: &SceneGeometry, rays: &[Ray], kind: Kind) -> usize {
            std::hint::black_box(stringify!($name));
            heliodon_pass(scene, rays, kind, callgrind_batch(), false).0
        }
    )*};
}
callgrind_passes!(
    callgrind_pass_100k_primary_nearest,
    callgrind_pass_100k_primary_any,
    callgrind_pass_100k_random_nearest,
    callgrind_pass_100k_random_any,
    callgrind_pass_3k_primary_nearest,
    callgrind_pass_3k_primary_any,
    callgrind_pass_3k_random_nearest,
    callgrind_pass_3k_random_any,
    callgrind_pass_hall_primary_nearest,
    callgrind_pass_hall_primary_any,
    callgrind_pass_hall_random_nearest,
    callgrind_pass_hall_random_any
);

/// The callgrind mode's batch: single rays, or packets with `HELIODON_RAYS_BATCH=packets`.
fn callgrind_batch() -> Batch {
    match std::env::var("HELIODON_RAYS_BATCH").as_deref() {
        Ok("packets") => Batch::Packets,
        _ => Batch::Single,
    }
}

/// The callgrind mode's passes over `CALLGRIND_RAYS` primary and random rays.
fn callgrind_mesh(name: &str, scene: &SceneGeometry, primary: &[Ray], random: &[Ray]) {
    // Whole rows (every 16th), so that neighbouring rays stay neighbours for packets.
    let primary: Vec<Ray> = primary
        .chunks(RES)
        .step_by(primary.len() / CALLGRIND_RAYS)
        .flatten()
        .copied()
        .collect();
    let random = &random[..CALLGRIND_RAYS];
    let (n, a) = (Kind::Nearest, Kind::Any);
    if name.contains("100k") {
        callgrind_pass_100k_primary_nearest(scene, &primary, n);
        callgrind_pass_100k_primary_any(scene, &primary, a);
        callgrind_pass_100k_random_nearest(scene, random, n);
        callgrind_pass_100k_random_any(scene, random, a);
    } else if name.contains("hall") {
        callgrind_pass_hall_primary_nearest(scene, &primary, n);
        callgrind_pass_hall_primary_any(scene, &primary, a);
        callgrind_pass_hall_random_nearest(scene, random, n);
        callgrind_pass_hall_random_any(scene, random, a);
    } else {
        callgrind_pass_3k_primary_nearest(scene, &primary, n);
        callgrind_pass_3k_primary_any(scene, &primary, a);
        callgrind_pass_3k_random_nearest(scene, random, n);
        callgrind_pass_3k_random_any(scene, random, a);
    }
}

/// The 3.7k bunny in a hall, written to `dir` as an OBJ file (both renderers load it from
/// there): a floor of planks and two walls of boards, a space-frame roof (two grids of
/// chords, their nodes joined by diagonal struts: long thin triangles across all three
/// axes, whose boxes are mostly empty space and overlap their neighbours', which spatial
/// splits cut down) under a pitched roof of two big quads (whose boxes hold the whole
/// frame), and a lamp post of 16 slivers beside the bunny. Returns its path.
fn hall(bunny: &TriangleMesh, dir: &Path) -> std::io::Result<PathBuf> {
    let b = bunny.bounds();
    let (c, r) = (b.centre(), 0.5 * b.extent().length());
    let s = 2.0 * r;
    let floor = b.min.y;
    let mut p: Vec<Vec3A> = bunny.positions().to_vec();
    let mut idx: Vec<[u32; 3]> = bunny.indices().to_vec();
    let mut quad = |a: Vec3A, u: Vec3A, v: Vec3A| {
        let k = p.len() as u32;
        p.extend([a, a + u, a + u + v, a + v]);
        idx.push([k, k + 1, k + 2]);
        idx.push([k, k + 2, k + 3]);
    };
    let corner = Vec3A::new(c.x - s, floor, c.z - s);
    let (x, y, z) = (Vec3A::X * 2.0 * s, Vec3A::Y * 2.0 * s, Vec3A::Z * 2.0 * s);
    for i in 0..64 {
        let f = i as f32 / 64.0;
        quad(corner + f * z, x, z / 64.0);
        quad(corner + f * x, x / 64.0, y);
        quad(corner + f * z, y, z / 64.0);
    }
    // A member from a to b: two crossed strips of width w.
    let width = 0.01 * s;
    let mut member = |a: Vec3A, b: Vec3A| {
        let d = b - a;
        let u = d.any_orthonormal_vector() * width;
        let v = d.normalize().cross(u);
        quad(a - 0.5 * u, d, u);
        quad(a - 0.5 * v, d, v);
    };
    // The space frame: a top grid of 12 × 12 cells at the walls' top, and a bottom grid
    // 0.7 cells lower, offset by half a cell, each bottom node strutted to the four top
    // nodes around it.
    let cells = 12;
    let cell = 2.0 * s / cells as f32;
    let top = |i: usize, k: usize| corner + y + Vec3A::new(i as f32 * cell, 0.0, k as f32 * cell);
    let bottom = |i: usize, k: usize| top(i, k) + Vec3A::new(0.5 * cell, -0.7 * cell, 0.5 * cell);
    for i in 0..=cells {
        for k in 0..=cells {
            if i < cells {
                member(top(i, k), top(i + 1, k));
            }
            if k < cells {
                member(top(i, k), top(i, k + 1));
            }
            if i < cells && k < cells {
                if i + 1 < cells {
                    member(bottom(i, k), bottom(i + 1, k));
                }
                if k + 1 < cells {
                    member(bottom(i, k), bottom(i, k + 1));
                }
                for (di, dk) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                    member(bottom(i, k), top(i + di, k + dk));
                }
            }
        }
    }
    // A pitched roof over it all, two big quads rising from the walls' top to a ridge.
    let eaves = corner + y + 0.5 * Vec3A::Y * cell;
    let ridge = 0.5 * z + 0.4 * y;
    quad(eaves, x, ridge);
    quad(eaves + z, x, ridge - z);
    let post = c + Vec3A::new(0.7 * r, floor - c.y, 0.2 * r);
    for i in 0..16 {
        let angle = |k: u32| std::f32::consts::TAU * k as f32 / 16.0;
        let at = |k: u32| post + 0.02 * s * Vec3A::new(angle(k).cos(), 0.0, angle(k).sin());
        quad(at(i), at(i + 1) - at(i), 0.75 * y);
    }
    let path = dir.join("hall.obj");
    let mut text = String::new();
    for v in &p {
        text += &format!("v {} {} {}\n", v.x, v.y, v.z);
    }
    for [a, b, c] in &idx {
        text += &format!("f {} {} {}\n", a + 1, b + 1, c + 1);
    }
    std::fs::write(&path, text)?;
    Ok(path)
}

fn bench_mesh(name: &str, path: &Path, m: TriangleMesh, peer: &mut Option<Peer>, dir: &Path) {
    let b = m.bounds();
    let (c, r) = (b.centre(), 0.5 * b.extent().length());
    let mut scene = SceneGeometry::new(vec![Shape::Mesh(m)]).expect("scene builds");
    if std::env::var_os("HELIODON_RAYS_ISA").is_some_and(|v| v == "baseline") {
        scene.set_isa(Isa::Baseline);
    }
    let threads = rayon::current_num_threads();
    println!(
        "\n{name}: {} triangles, {} BVH nodes, depth {}, box test {}; load average {} at the start",
        scene.triangle_count(),
        scene.triangle_bvh().node_count(),
        scene.triangle_bvh().depth(),
        scene.triangle_bvh().isa().name(),
        load_average()
    );
    let primary: Vec<Ray> = (0..RES * RES)
        .map(|i| camera_ray(i % RES, i / RES, c, r))
        .collect();
    let mut rng = Rng(42);
    let random: Vec<Ray> = (0..RANDOM_RAYS)
        .map(|_| {
            let o = c + r * rng.in_ball().normalize_or(Vec3A::Y);
            let target = c + r * rng.in_ball();
            Ray::infinite(o, (target - o).normalize_or(Vec3A::Y))
        })
        .collect();
    if std::env::var_os("HELIODON_RAYS_CALLGRIND").is_some() {
        callgrind_mesh(name, &scene, &primary, &random);
        return;
    }
    let peer_name = peer
        .as_ref()
        .map_or("(no peer)".to_owned(), |p| p.version.clone());
    println!("| {name} | heliodon M rays/s ({threads} threads) | heliodon, packets of {PACKET_SIZE} | Embree M rays/s ({peer_name}) | ratio | ratio, packets | heliodon 1 thread | hit % heliodon / Embree |");
    println!("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: |");
    for (label, rays) in [("primary 1024²", &primary), ("random 2²⁰", &random)] {
        let mut peer_hits = None;
        if let Some(p) = peer.as_mut() {
            peer_hits = p.load(path, rays, dir);
            if peer_hits.is_none() {
                println!("Mitsuba peer failed to load the rays; going on without it");
                *peer = None;
            }
        }
        for kind in [Kind::Nearest, Kind::Surface, Kind::Any] {
            // Untimed passes: caches, rayon's threads, Dr.Jit's kernel compilation.
            let (hits, _) = heliodon_pass(&scene, rays, kind, Batch::Single, true);
            let (packet_hits, _) = heliodon_pass(&scene, rays, kind, Batch::Packets, true);
            assert_eq!(packet_hits, hits, "packets hit as single rays do");
            if let Some(p) = peer.as_mut() {
                if p.time(kind).is_none() {
                    *peer = None;
                }
            }
            let mut single = Vec::new();
            let mut packets = Vec::new();
            let mut theirs = Vec::new();
            for _ in 0..ROUNDS {
                let (h, secs) = heliodon_pass(&scene, rays, kind, Batch::Single, true);
                assert_eq!(h, hits, "the same rays hit the same");
                single.push(secs);
                let (h, secs) = heliodon_pass(&scene, rays, kind, Batch::Packets, true);
                assert_eq!(h, hits, "the same rays hit the same");
                packets.push(secs);
                if let Some(secs) = peer.as_mut().and_then(|p| p.time(kind)) {
                    theirs.push(secs);
                }
            }
            let (h1, one) = heliodon_pass(&scene, rays, kind, Batch::Single, false);
            assert_eq!(h1, hits, "one thread and all agree");
            let single = rate(rays.len(), median(single));
            let packets = rate(rays.len(), median(packets));
            let (theirs, ratio, packet_ratio) = if theirs.len() == ROUNDS {
                let e = rate(rays.len(), median(theirs));
                (
                    format!("{e:.1}"),
                    format!("{:.2}", single / e),
                    format!("{:.2}", packets / e),
                )
            } else {
                ("–".into(), "–".into(), "–".into())
            };
            let pct = |h: usize| format!("{:.2}", 100.0 * h as f64 / rays.len() as f64);
            let what = match kind {
                Kind::Nearest => "nearest hit",
                Kind::Surface => "nearest hit with surface",
                Kind::Any => "any hit",
            };
            println!(
                "| {label} {what} | {single:.1} | {packets:.1} | {theirs} | {ratio} | {packet_ratio} | {:.1} | {} / {} |",
                rate(rays.len(), one),
                pct(hits),
                peer_hits.map_or("–".into(), pct)
            );
        }
    }
    println!(
        "medians of {ROUNDS} alternating passes; load average {} at the end",
        load_average()
    );
}

fn main() {
    if !std::env::args().any(|a| a == "--bench") {
        return;
    }
    let load = |name: &str| {
        let p = mesh_path(name);
        if !p.exists() {
            println!("skipping {name}: {} not found", p.display());
            return None;
        }
        Some(load_mesh(&p, &MeshLimits::default()).expect("mesh loads"))
    };
    let dir = tempfile::tempdir().expect("temporary directory");
    if std::env::var_os("HELIODON_RAYS_CALLGRIND").is_some() {
        for name in ["bunny_100k.ply", "bunny.obj"] {
            if let Some(m) = load(name) {
                bench_mesh(name, &mesh_path(name), m, &mut None, dir.path());
            }
        }
        if let Some(m) = load("bunny.obj") {
            let hall_path = hall(&m, dir.path()).expect("hall written");
            let m = load_mesh(&hall_path, &MeshLimits::default()).expect("hall loads");
            bench_mesh("hall", &hall_path, m, &mut None, dir.path());
        }
        return;
    }
    let mut peer = Peer::start(rayon::current_num_threads());
    if let Some(m) = load("bunny_100k.ply") {
        let shapes = vec![Shape::Mesh(m.clone())];
        let mut best = f64::INFINITY;
        for _ in 0..3 {
            let t = Instant::now();
            let s = SceneGeometry::new(shapes.clone()).expect("scene builds");
            best = best.min(t.elapsed().as_secs_f64());
            drop(s);
        }
        println!(
            "build bunny_100k ({} triangles): {:.1} ms (best of 3)",
            m.triangle_count(),
            best * 1e3
        );
        let name = "bunny_100k.ply";
        bench_mesh(name, &mesh_path(name), m, &mut peer, dir.path());
    }
    if let Some(m) = load("bunny.obj") {
        bench_mesh(
            "bunny.obj",
            &mesh_path("bunny.obj"),
            m.clone(),
            &mut peer,
            dir.path(),
        );
        let hall_path = hall(&m, dir.path()).expect("hall written");
        let m = load_mesh(&hall_path, &MeshLimits::default()).expect("hall loads");
        bench_mesh("hall", &hall_path, m, &mut peer, dir.path());
    }
}
