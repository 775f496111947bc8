//! "Save scene" reproduces the view exactly: against a live server, the page's frame after
//! `n` passes and its saved EXR are bit for bit what the facade's batch render of the saved
//! scene (`[film] spp = n`, as `heliodon render` renders it) gives.

mod common;

use common::{connect, next_frame, next_text, origin, send_text, start_scene, view};
use heliodon::{RenderOptions, Scene};
use heliodon_image::{Limits, WriteOptions};
use heliodon_view::frame::{encode_frame, HEADER_BYTES};

/// A sphere on a holdout plane under the Preetham sky and its sun, Gaussian filter.
const SCENE: &str = r#"
[camera]
position = [0, 1, 3]
look_at = [0, 0.3, 0]
[film]
width = 20
height = 14
spp = 64
seed = 5
filter = "gaussian"
output = "out.exr"
[[shape]]
type = "plane"
size = [10, 10]
holdout = true
[[shape]]
type = "sphere"
radius = 0.3
translate = [0, 0.3, 0]
material = { type = "diffuse", reflectance = [0.7, 0.5, 0.3] }
[sky]
model = "preetham"
turbidity = 3
[sun]
latitude_deg = 55.7858
longitude_deg = 12.5233
time = "2026-03-20T12:00:00+01:00"
"#;

/// Passes the view stops at.
const SPP: u32 = 5;

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_saved_scene_renders_the_views_very_pixels() {
    let run = start_scene(SCENE, SPP).await;
    let mut ws = connect(&run, Some(&origin(&run)), &run.token)
        .await
        .unwrap();
    let hello = next_text(&mut ws).await.unwrap();
    let mut params = hello["params"].clone();
    params["minutes"] = serde_json::json!(15 * 60 + 30);
    send_text(&mut ws, view(1, &params)).await;
    // The newest frame wins: wait for the one of SPP passes (the worker then rests). Header
    // words 1..8: generation, width, height, spp, flags, ...
    let frame = loop {
        let (words, bytes) = next_frame(&mut ws).await;
        if words[1] == 1 && words[4] == SPP && words[5] == 0 {
            break bytes;
        }
    };
    for what in ["scene", "exr"] {
        let save = serde_json::json!({"type": "save", "what": what, "operator": "reinhard2002", "exposure_ev": 0.0, "gamma18": false});
        send_text(&mut ws, save.to_string()).await;
    }
    let scene_dir = run.dir.path().join("scene");
    let mut saved = Vec::new();
    while saved.len() < 2 {
        let m = next_text(&mut ws).await.expect("the socket stays open");
        assert_ne!(m["type"], "error", "{m}");
        if m["type"] == "saved" {
            assert_eq!(m["spp"], SPP);
            saved.push(scene_dir.join(m["file"].as_str().unwrap()));
        }
    }
    // What `heliodon render` does with the saved scene: its frame 0 at its own settings.
    let scene = Scene::load(&saved[0]).unwrap();
    assert_eq!(scene.description().film.spp, SPP);
    let batch = scene.render_frame(0, &RenderOptions::default()).unwrap();
    // The page's frame: the same RGBE bytes.
    let want = encode_frame(&batch.radiance, 1, SPP, false);
    assert_eq!(frame.len(), want.len());
    let differing = frame[HEADER_BYTES..]
        .iter()
        .zip(&want[HEADER_BYTES..])
        .filter(|(a, b)| a != b)
        .count();
    assert_eq!(differing, 0, "RGBE bytes differ");
    // The saved EXR: the same values as the batch render written the same way.
    let again = run.dir.path().join("batch.exr");
    heliodon_image::write(&again, &batch.radiance, &WriteOptions::default()).unwrap();
    let page = heliodon_image::read(&saved[1], &Limits::default()).unwrap();
    let render = heliodon_image::read(&again, &Limits::default()).unwrap();
    assert_eq!(page.data(), render.data());
    assert!(render.data().iter().any(|&v| v > 0.0));
}
