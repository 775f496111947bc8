//! The hostile-input suite (issue 14, docs/reliability.md): each reproducer of the attack on
//! the CLI runs the binary under an address-space cap (`prlimit --as`, where util-linux has
//! it) and a timeout, and must end with exit status 2 and a one-line message — no panic, no
//! abort, no hang, no temporary file left, no NaN or Inf written.
//!
//! The fixtures are made here, in a fresh temporary folder per test, so the suite needs no
//! files, root or network. Items 5, 9 and 12 of the issue (resume, inputs overwritten, output
//! path policy) are tested with the application crate. Unix only: it makes FIFOs and links
//! to `/dev/zero`.
#![cfg(unix)]

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Address-space cap for every run: 3 GiB, far below what the reproducers used to ask for
/// (8 TB, 15 GB) and above what a debug build with its thread stacks maps.
const ADDRESS_SPACE_BYTES: u64 = 3 << 30;
/// Wall-clock limit for one run: a hang (a FIFO read) is a failure, not a stuck suite.
const TIMEOUT: Duration = Duration::from_secs(60);

struct Run {
    code: Option<i32>,
    stderr: String,
    stdout: String,
}

fn prlimit_available() -> bool {
    Command::new("prlimit")
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

/// Runs `heliodon ARGS` in `dir` under the memory cap and the timeout.
fn run_in(dir: &Path, args: &[&str], env: &[(&str, &str)]) -> Run {
    let bin = env!("CARGO_BIN_EXE_heliodon");
    let mut command = if prlimit_available() {
        let mut c = Command::new("prlimit");
        c.arg(format!("--as={ADDRESS_SPACE_BYTES}"))
            .arg("--")
            .arg(bin);
        c
    } else {
        Command::new(bin)
    };
    command
        .args(args)
        .current_dir(dir)
        .env("HELIODON_CACHE_DIR", "")
        .env_remove("HELIODON_MAX_MEMORY_MIB")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped());
    for (k, v) in env {
        command.env(k, v);
    }
    let mut child = command.spawn().expect("the heliodon binary runs");
    let started = Instant::now();
    loop {
        if child.try_wait().expect("waiting works").is_some() {
            break;
        }
        if started.elapsed() > TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            panic!("heliodon {args:?} hung (killed after {TIMEOUT:?})");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = child.wait_with_output().expect("output is collected");
    Run {
        code: out.status.code(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
    }
}

/// Runs a reproducer that must be refused: exit 2, one line on stderr that contains every
/// word of `expect`, and no temporary file left in `dir`.
fn refused(dir: &Path, args: &[&str], expect: &[&str]) -> String {
    refused_with_env(dir, args, &[], expect)
}

fn refused_with_env(dir: &Path, args: &[&str], env: &[(&str, &str)], expect: &[&str]) -> String {
    let run = run_in(dir, args, env);
    let message = run.stderr.trim_end().to_string();
    assert_eq!(
        run.code,
        Some(2),
        "heliodon {args:?}: exit {:?}, stderr:\n{}\nstdout:\n{}",
        run.code,
        run.stderr,
        run.stdout
    );
    assert_eq!(
        message.lines().count(),
        1,
        "heliodon {args:?}: not one line:\n{message}"
    );
    assert!(message.starts_with("heliodon: "), "{message}");
    assert!(
        message.len() < 500,
        "heliodon {args:?}: {} bytes",
        message.len()
    );
    for word in expect {
        assert!(
            message.contains(word),
            "heliodon {args:?}: {message:?} does not say {word:?}"
        );
    }
    assert_no_temporaries(dir);
    message
}

fn assert_no_temporaries(dir: &Path) {
    for entry in walk(dir) {
        let name = entry.file_name().unwrap().to_string_lossy().into_owned();
        assert!(
            !(name.starts_with('.') && name.ends_with(".tmp")),
            "temporary file left: {}",
            entry.display()
        );
    }
}

fn walk(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir(dir).unwrap().flatten() {
        let path = entry.path();
        if entry.file_type().unwrap().is_dir() {
            out.extend(walk(&path));
        } else {
            out.push(path);
        }
    }
    out
}

fn mkfifo(path: &Path) {
    let status = Command::new("mkfifo")
        .arg(path)
        .status()
        .expect("mkfifo runs");
    assert!(status.success());
}

/// A 64 × 32 radiance ramp, 10⁻² … 10² across the width.
fn ramp(width: u32, height: u32) -> heliodon_image::RgbImage {
    let mut image = heliodon_image::RgbImage::new(width, height);
    for y in 0..height {
        for x in 0..width {
            let l = 10f32.powf(-2.0 + 4.0 * x as f32 / (width - 1) as f32);
            image.set(x, y, [l, l * 0.7, l * 0.4]);
        }
    }
    image
}

/// Three bracket PNGs `b0.png b1.png b2.png`, two stops apart, tone mapped with γ 2.2.
fn brackets(dir: &Path) {
    let image = ramp(64, 32);
    for k in 0..3 {
        let gain = 0.01 * 4f32.powi(k);
        let mut shot = image.clone();
        for v in shot.data_mut() {
            *v = (*v * gain).clamp(0.0, 1.0).powf(1.0 / 2.2);
        }
        heliodon_image::codec::write_png(dir.join(format!("b{k}.png")), &shot, Default::default())
            .unwrap();
    }
}

/// A small scene: a sphere under a uniform sky and a sun, `extra` appended to `[sun]`'s table
/// or anywhere after it.
fn scene(dir: &Path, name: &str, sun: &str, rest: &str) -> String {
    let text = format!(
        r#"
[camera]
position = [0, 1, 3]
look_at = [0, 0.3, 0]
[film]
width = 8
height = 6
spp = 1
output = "out/{name}.exr"
[sky]
model = "uniform"
radiance = [0.5, 0.5, 0.5]
[sun]
zenith_deg = 40
azimuth_deg = 200
{sun}
{rest}
"#
    );
    std::fs::write(dir.join(format!("{name}.toml")), text).unwrap();
    format!("{name}.toml")
}

const SPHERE: &str = "[[shape]]\ntype = \"sphere\"\nradius = 0.3\n";

// ---- item 1: panics at the edge of the date library's range ----

#[test]
fn dates_at_the_end_of_the_calendar_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let date = "--date=+262142-12-31";
    let place = ["--lat", "0", "--lon", "-179"];
    let mut render = vec!["sky", "render"];
    render.extend(place);
    render.extend([date, "-o", "a.png"]);
    refused(d, &render, &["262142"]);
    render.extend(["--algorithm", "lecture", "--frames", "2"]);
    refused(d, &render, &["262142"]);
    let mut compare = vec!["sky", "compare"];
    compare.extend(place);
    compare.extend([date, "-o", "c.png"]);
    refused(d, &compare, &["262142"]);
    // The first day of the calendar, east of Greenwich.
    refused(
        d,
        &[
            "sky",
            "render",
            "--lat",
            "0",
            "--lon",
            "179",
            "--date=-262143-01-01",
            "-o",
            "a.png",
        ],
        &["262143"],
    );
}

// ---- item 2: allocations beyond the memory budget ----

#[test]
fn jobs_over_the_memory_budget_are_refused_before_allocating() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    brackets(d);
    // 10¹² samples asked 8 TB of an allocator before; no more samples can be taken than there
    // are candidate pixels, so the merge now works within a few MiB.
    let merge = [
        "merge",
        "b0.png",
        "b1.png",
        "b2.png",
        "--times",
        "1/16,1/4,1",
        "--samples",
        "1000000000000",
        "-o",
        "m.exr",
    ];
    let run = run_in(d, &merge, &[]);
    assert_eq!(run.code, Some(0), "{}", run.stderr);
    let merged = heliodon_image::codec::read(d.join("m.exr"), &Default::default()).unwrap();
    assert!(merged.data().iter().all(|v| v.is_finite()));
    std::fs::remove_file(d.join("m.exr")).unwrap();
    refused(
        d,
        &[
            "sky",
            "render",
            "--sun-zenith",
            "30",
            "--projection",
            "angular",
            "--width",
            "16384",
            "-o",
            "x.exr",
        ],
        &["16384", "--max-memory-mib"],
    );
    let film = scene(d, "big", "", SPHERE).replace(".toml", "");
    let text = std::fs::read_to_string(d.join(format!("{film}.toml")))
        .unwrap()
        .replace("width = 8", "width = 16384")
        .replace("height = 6", "height = 16384");
    std::fs::write(d.join("big.toml"), text).unwrap();
    refused(d, &["render", "big.toml"], &["16384", "--max-memory-mib"]);
    // The budget covers tone mapping too: a 1024 × 512 image does not fit 4 MiB.
    heliodon_image::codec::write(d.join("wide.pfm"), &ramp(1024, 512), &Default::default())
        .unwrap();
    refused(
        d,
        &[
            "--max-memory-mib",
            "4",
            "tonemap",
            "wide.pfm",
            "-o",
            "w.png",
        ],
        &["4 MiB"],
    );
    refused_with_env(
        d,
        &["tonemap", "wide.pfm", "-o", "w.png"],
        &[("HELIODON_MAX_MEMORY_MIB", "4")],
        &["4 MiB"],
    );
    refused_with_env(
        d,
        &["info", "wide.pfm"],
        &[("HELIODON_MAX_MEMORY_MIB", "lots")],
        &["HELIODON_MAX_MEMORY_MIB"],
    );
    assert!(!d.join("w.png").exists() && !d.join("m.exr").exists());
}

// ---- item 3: unbounded reads ----

#[test]
fn endless_and_oversized_files_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    refused(
        d,
        &["render", "/dev/zero"],
        &["/dev/zero", "not a regular file"],
    );
    refused(
        d,
        &["color", "spectrum", "/dev/zero"],
        &["/dev/zero", "not a regular file"],
    );
    std::os::unix::fs::symlink("/dev/zero", d.join("zero.obj")).unwrap();
    let s = scene(
        d,
        "mesh",
        "",
        "[[shape]]\ntype = \"mesh\"\nfile = \"zero.obj\"\n",
    );
    refused(d, &["render", &s], &["zero.obj", "not a regular file"]);
    std::os::unix::fs::symlink("/dev/zero", d.join("zero.csv")).unwrap();
    brackets(d);
    refused(
        d,
        &[
            "merge",
            "b0.png",
            "b1.png",
            "--times",
            "1,2",
            "--response",
            "zero.csv",
            "-o",
            "m.exr",
        ],
        &["zero.csv", "not a regular file"],
    );
    // A sparse 17 MiB scene file: over the 16 MiB limit, refused without reading it.
    let big = std::fs::File::create(d.join("huge.toml")).unwrap();
    big.set_len(17 << 20).unwrap();
    refused(d, &["render", "huge.toml"], &["huge.toml", "16 MiB"]);
}

// ---- item 4: FIFOs ----

#[test]
fn fifos_are_refused_without_blocking() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    brackets(d);
    for name in ["f.png", "f.toml", "f.obj", "f.hdr", "f.csv"] {
        mkfifo(&d.join(name));
    }
    refused(
        d,
        &["merge", "f.png", "b1.png", "--times", "1,2", "-o", "m.exr"],
        &["f.png", "FIFO"],
    );
    refused(d, &["render", "f.toml"], &["f.toml", "FIFO"]);
    let s = scene(
        d,
        "fifomesh",
        "",
        "[[shape]]\ntype = \"mesh\"\nfile = \"f.obj\"\n",
    );
    refused(d, &["render", &s], &["f.obj", "FIFO"]);
    let s = scene(d, "fifoenv", "", "[environment]\nfile = \"f.hdr\"\n");
    refused(d, &["render", &s], &["f.hdr", "FIFO"]);
    refused(d, &["color", "spectrum", "f.csv"], &["f.csv", "FIFO"]);
    refused(
        d,
        &["envmap", "convert", "f.hdr", "o.exr", "--to", "angular"],
        &["f.hdr", "FIFO"],
    );
}

// ---- item 6: wrong results with exit 0 ----

#[test]
fn unphysical_scene_values_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for (name, sun) in [
        ("nan", "irradiance = [nan, 1, 1]"),
        ("inf", "irradiance = [inf, inf, inf]"),
        ("huge", "irradiance = [3e38, 3e38, 3e38]"),
        ("negative", "irradiance = [-100, -100, -100]"),
    ] {
        let s = scene(d, name, sun, SPHERE);
        refused(d, &["render", &s], &["sun.irradiance"]);
    }
    let s = scene(d, "sky", "", SPHERE).replace(".toml", "");
    let text = std::fs::read_to_string(d.join(format!("{s}.toml")))
        .unwrap()
        .replace(
            "radiance = [0.5, 0.5, 0.5]",
            "radiance = [3e38, 3e38, 3e38]",
        );
    std::fs::write(d.join("sky.toml"), text).unwrap();
    refused(d, &["render", "sky.toml"], &["sky.radiance"]);
    let s = scene(
        d,
        "planet",
        "",
        "[[shape]]\ntype = \"sphere\"\nradius = 1e30\n",
    );
    refused(d, &["render", &s], &["radius"]);
    let s = scene(
        d,
        "far",
        "",
        "[[shape]]\ntype = \"sphere\"\nradius = 1\ntranslate = [1e30, 0, 0]\n",
    );
    refused(d, &["render", &s], &["shape[0]"]);
    let s = scene(
        d,
        "plane",
        "",
        "[[shape]]\ntype = \"plane\"\nsize = [1e30, 1e30]\n",
    );
    refused(d, &["render", &s], &["shape[0].size"]);
    // azimuth_deg = inf is reported as the azimuth, not the zenith.
    let s = scene(d, "azimuth", "", SPHERE);
    let text = std::fs::read_to_string(d.join(&s))
        .unwrap()
        .replace("azimuth_deg = 200", "azimuth_deg = inf");
    std::fs::write(d.join(&s), text).unwrap();
    let message = refused(d, &["render", &s], &["sun.azimuth_deg"]);
    assert!(!message.contains("zenith"), "{message}");
    assert!(!d.join("out").exists() || walk(&d.join("out")).is_empty());
}

/// An environment map whose pixels are `value`, written as `name` (format from the
/// extension).
fn flat_map(dir: &Path, name: &str, value: f32) {
    let mut image = heliodon_image::RgbImage::new(32, 16);
    image.data_mut().fill(value);
    heliodon_image::codec::write(dir.join(name), &image, &Default::default()).unwrap();
}

#[test]
fn environment_maps_that_overflow_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    flat_map(d, "bright.pfm", 3e38);
    let s = scene(d, "pfm", "", "[environment]\nfile = \"bright.pfm\"\n");
    refused(d, &["render", &s], &["bright.pfm"]);
    flat_map(d, "ok.pfm", 1.0);
    let s = scene(
        d,
        "scale",
        "",
        "[environment]\nfile = \"ok.pfm\"\nscale = 3e38\n",
    );
    refused(d, &["render", &s], &["scale"]);
    // An RGBE map whose every pixel has exponent 255 (≈ 2¹¹⁹ W·m⁻²·sr⁻¹).
    let mut rgbe = b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y 4 +X 8\n".to_vec();
    for _ in 0..32 {
        rgbe.extend([200, 200, 200, 255]);
    }
    std::fs::write(d.join("e255.hdr"), rgbe).unwrap();
    let s = scene(d, "rgbe", "", "[environment]\nfile = \"e255.hdr\"\n");
    refused(d, &["render", &s], &["e255.hdr"]);
}

#[test]
fn exposures_and_times_that_overflow_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    brackets(d);
    heliodon_image::codec::write(d.join("ramp.pfm"), &ramp(64, 32), &Default::default()).unwrap();
    refused(
        d,
        &["tonemap", "ramp.pfm", "-o", "t.png", "--exposure", "200"],
        &["--exposure"],
    );
    refused(
        d,
        &[
            "sky",
            "render",
            "--sun-zenith",
            "30",
            "--width",
            "32",
            "-o",
            "s.png",
            "--exposure",
            "200",
        ],
        &["--exposure"],
    );
    let s = scene(
        d,
        "exposure",
        "",
        &format!("{SPHERE}[tonemap]\nexposure = 200\n"),
    );
    refused(d, &["render", &s], &["exposure"]);
    for times in ["1e-300,2e-300,4e-300", "1e300,2e300,4e300"] {
        refused(
            d,
            &[
                "merge", "b0.png", "b1.png", "b2.png", "--times", times, "-o", "m.exr",
            ],
            &["exposure 0", "[1e-12, 1e12] s"],
        );
    }
    let zero: String = (0..256).map(|z| format!("{z},0,0,0\n")).collect();
    std::fs::write(d.join("zero.csv"), format!("z,r,g,b\n{zero}")).unwrap();
    refused(
        d,
        &[
            "merge",
            "b0.png",
            "b1.png",
            "--times",
            "1,2",
            "--response",
            "zero.csv",
            "-o",
            "m.exr",
        ],
        &["zero.csv"],
    );
    assert!(!d.join("m.exr").exists() && !d.join("t.png").exists());
}

// ---- item 7: temporary files ----

#[test]
fn stale_temporaries_are_swept_and_sigint_leaves_none() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    heliodon_image::codec::write(d.join("ramp.pfm"), &ramp(64, 32), &Default::default()).unwrap();
    // A temporary of a process that no longer runs (PID above Linux's pid_max, 2²²).
    let stale = d.join(".x.exr.4194304.0.tmp");
    std::fs::write(&stale, vec![0u8; 8192]).unwrap();
    let run = run_in(d, &["convert", "ramp.pfm", "x.exr"], &[]);
    assert_eq!(run.code, Some(0), "{}", run.stderr);
    assert!(!stale.exists(), "the stale temporary is swept");
    assert_no_temporaries(d);

    // SIGINT in the middle of a write: a 4096 × 2048 EXR takes a while; stop the process as
    // soon as its temporary file appears.
    heliodon_image::codec::write(d.join("big.pfm"), &ramp(4096, 2048), &Default::default())
        .unwrap();
    let mut child = Command::new(env!("CARGO_BIN_EXE_heliodon"))
        .args(["convert", "big.pfm", "big.exr"])
        .current_dir(d)
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let started = Instant::now();
    let mut seen = false;
    while started.elapsed() < TIMEOUT && child.try_wait().unwrap().is_none() {
        let writing = std::fs::read_dir(d)
            .unwrap()
            .flatten()
            .any(|e| e.file_name().to_string_lossy().starts_with(".big.exr."));
        if writing {
            seen = true;
            let status = Command::new("kill")
                .args(["-INT", &child.id().to_string()])
                .status()
                .unwrap();
            assert!(status.success());
            break;
        }
        std::thread::sleep(Duration::from_millis(1));
    }
    let status = child.wait().unwrap();
    if seen {
        // Interrupted (130) or, if the signal came after the rename, done (0).
        assert!(matches!(status.code(), Some(130) | Some(0)), "{status:?}");
        assert_no_temporaries(d);
    } else {
        // The write finished before a poll saw it; the sweep test above still holds.
        assert!(status.success());
    }
}

// ---- item 8: bytes that do not match the extension ----

#[test]
fn outputs_get_the_format_their_extension_names() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    brackets(d);
    refused(
        d,
        &[
            "sun", "path", "--lat", "40", "--lon", "0", "--year", "2024", "-o", "sp.exr",
        ],
        &["sp.exr", ".png"],
    );
    refused(
        d,
        &["sky", "compare", "--sun-elevations", "30", "-o", "c.exr"],
        &["c.exr", ".png"],
    );
    refused(
        d,
        &[
            "merge", "b0.png", "b1.png", "--times", "1,2", "-o", "m.exr", "--fusion", "x.bmp",
        ],
        &["x.bmp"],
    );
    for name in ["sp.exr", "c.exr", "m.exr", "x.bmp"] {
        assert!(!d.join(name).exists(), "{name} was written");
    }
}

// ---- item 10: partial success ----

#[test]
fn merge_writes_all_outputs_or_none() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    brackets(d);
    std::fs::create_dir(d.join("taken.png")).unwrap();
    std::fs::create_dir(d.join("taken.csv")).unwrap();
    for extra in [["--fusion", "taken.png"], ["--save-response", "taken.csv"]] {
        let mut args = vec!["merge", "b0.png", "b1.png", "--times", "1,2", "-o", "m.exr"];
        args.extend(extra);
        refused(d, &args, &[extra[1]]);
        assert!(
            !d.join("m.exr").exists(),
            "-o was written though {extra:?} fails"
        );
    }
}

// ---- item 11: messages and exit statuses ----

#[test]
fn parse_errors_are_one_short_line() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("typo.toml"), "[camera]\nposition = [0, 1]\n").unwrap();
    refused(d, &["render", "typo.toml"], &["typo.toml", "line 2"]);
    let deep = format!("a = {}{}\n", "[".repeat(100_000), "]".repeat(100_000));
    std::fs::write(d.join("deep.toml"), deep).unwrap();
    refused(d, &["render", "deep.toml"], &["deep.toml", "line 1"]);
}

#[test]
fn special_files_are_named_as_such_and_bad_headers_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    mkfifo(&d.join("f.exr"));
    refused(d, &["info", "."], &["directory"]);
    refused(d, &["info", "f.exr"], &["FIFO"]);
    refused(d, &["info", "/dev/zero"], &["character device"]);
    let header = |extra: &str| {
        let mut bytes =
            format!("#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n{extra}\n\n-Y 1 +X 1\n").into_bytes();
        bytes.extend([128, 128, 128, 129]);
        bytes
    };
    std::fs::write(
        d.join("exposure.hdr"),
        header("EXPOSURE=1e300\nEXPOSURE=1e300"),
    )
    .unwrap();
    refused(d, &["info", "exposure.hdr"], &["EXPOSURE"]);
    std::fs::write(d.join("colorcorr.hdr"), header("COLORCORR=0 1 1")).unwrap();
    refused(d, &["convert", "colorcorr.hdr", "c.exr"], &["COLORCORR"]);
    std::fs::write(
        d.join("latin1.csv"),
        b"wavelength_nm,value\n400,1\n500,2 \xb5W\n",
    )
    .unwrap();
    refused(
        d,
        &["color", "spectrum", "latin1.csv"],
        &["latin1.csv", "UTF-8"],
    );
}

#[test]
fn decoded_values_that_overflow_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // A valid XYZE pixel at the top of the exponent range converts to Rec.709 beyond f32.
    let mut xyze = b"#?RADIANCE\nFORMAT=32-bit_rle_xyze\n\n-Y 1 +X 2\n".to_vec();
    xyze.extend([255, 10, 255, 255, 128, 128, 128, 129]);
    std::fs::write(d.join("xyze.hdr"), xyze).unwrap();
    refused(d, &["convert", "xyze.hdr", "x.exr"], &["xyze.hdr"]);
    // Near-collinear primaries make the conversion matrix blow up.
    let mut prim =
        b"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\nPRIMARIES=0.64 0.33 0.30 0.60 0.470001 0.465 0.3127 0.329\n\n-Y 1 +X 1\n"
            .to_vec();
    prim.extend([200, 100, 50, 250]);
    std::fs::write(d.join("prim.hdr"), prim).unwrap();
    refused(d, &["convert", "prim.hdr", "p.exr"], &["prim.hdr"]);
    assert!(!d.join("x.exr").exists() && !d.join("p.exr").exists());
    // A PFM holding NaN is the input's fault: named, exit 2, nothing written.
    let mut nan = b"PF\n1 1\n-1.0\n".to_vec();
    for v in [f32::NAN, 1.0, 1.0] {
        nan.extend(v.to_le_bytes());
    }
    std::fs::write(d.join("nan.pfm"), nan).unwrap();
    refused(d, &["convert", "nan.pfm", "n.exr"], &["nan.pfm", "NaN"]);
    assert!(!d.join("n.exr").exists());
}
