//! The page's newer messages against a live server on a loopback port: tone-mapping
//! parameters, aerosol and pan in the view, the sun path, the panorama's sun, and "Render
//! day" (its checks, progress, cancel, and the video served only by the id the server gave,
//! only with the token). Bad values get an error and the socket stays.

use std::time::Duration;

use futures_util::StreamExt;
use tokio_tungstenite::tungstenite::Message;

mod common;

use common::*;

/// Waits for a message of `kind`; the errors before it are returned too.
async fn until(ws: &mut Socket, kind: &str) -> (serde_json::Value, Vec<serde_json::Value>) {
    let mut errors = Vec::new();
    loop {
        let m = next_text(ws)
            .await
            .unwrap_or_else(|| panic!("closed before {kind}"));
        if m["type"] == kind {
            return (m, errors);
        }
        if m["type"] == "error" {
            eprintln!("error while waiting for {kind}: {m}");
            errors.push(m);
        }
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bad_values_of_the_new_controls_get_an_error_and_the_socket_stays() {
    let run = start().await;
    let mut ws = connect(&run, Some(&origin(&run)), &run.token)
        .await
        .unwrap();
    let hello = next_text(&mut ws).await.unwrap();
    assert_eq!(hello["operators"].as_array().unwrap().len(), 12);
    assert_eq!(hello["aerosols"][0], "continental");
    // The page starts with the scene's own tone mapping.
    assert_eq!(
        hello["tonemap"],
        serde_json::json!({"operator": "pbr-neutral", "params": {"desaturation": 0.2}, "exposure_ev": 0.5})
    );
    assert!(hello["sun_path"]["points"].as_array().unwrap().len() > 100);
    let params = hello["params"].clone();
    for (key, value, words) in [
        ("aerosol", serde_json::json!("volcanic"), "sky.aerosol"),
        (
            "aerosol_optical_depth",
            serde_json::json!(7.5),
            "aerosol_optical_depth",
        ),
        (
            "angstrom_exponent",
            serde_json::json!(-2),
            "angstrom_exponent",
        ),
    ] {
        let mut p = params.clone();
        p[key] = value;
        send_text(&mut ws, view(1, &p)).await;
        let (m, _) = until(&mut ws, "error").await;
        assert!(m["message"].as_str().unwrap().contains(words), "{m}");
    }
    let mut p = params.clone();
    p["camera"]["pan"] = serde_json::json!([0, 1e9, 0]);
    send_text(&mut ws, view(2, &p)).await;
    let (m, _) = until(&mut ws, "error").await;
    assert!(m["message"].as_str().unwrap().contains("pan"), "{m}");
    for day in [
        serde_json::json!({"type": "render_day", "width": 4, "frames": 4, "spp": 1}),
        serde_json::json!({"type": "render_day", "width": 32, "frames": 100000, "spp": 1}),
        serde_json::json!({"type": "render_day", "width": 32, "frames": 4, "spp": 0}),
    ] {
        send_text(&mut ws, day.to_string()).await;
        let (m, _) = until(&mut ws, "error").await;
        assert!(
            m["message"].as_str().unwrap().starts_with("render day"),
            "{m}"
        );
    }
    // A tone-mapping parameter out of its domain, an unknown one, a bad word.
    send_text(&mut ws, view(3, &params)).await;
    next_frame(&mut ws).await;
    next_frame(&mut ws).await;
    for (operator, tone) in [
        ("drago2003", serde_json::json!({"bias": 1.5})),
        ("aces", serde_json::json!({"variant": "filmic"})),
        ("reinhard2002", serde_json::json!({"kee": 0.3})),
        ("agx", serde_json::json!({"x": [1, 2]})),
    ] {
        let save = serde_json::json!({"type": "save", "what": "png", "operator": operator, "params": tone, "exposure_ev": 0.0, "gamma18": false});
        send_text(&mut ws, save.to_string()).await;
        let (m, _) = until(&mut ws, "error").await;
        assert!(m["message"].as_str().is_some(), "{m}");
    }
    // The socket still works: a good view with the new controls renders, and the sun
    // path comes with its reply.
    let mut p = params.clone();
    p["sky_model"] = serde_json::json!("atmosphere");
    p["aerosol"] = serde_json::json!("maritime");
    p["aerosol_optical_depth"] = serde_json::json!(0.3);
    p["angstrom_exponent"] = serde_json::json!(0.8);
    p["camera"]["pan"] = serde_json::json!([0.2, 0.0, 0.0]);
    send_text(&mut ws, view(4, &p)).await;
    let (times, errors) = until(&mut ws, "sun_times").await;
    assert!(errors.is_empty(), "{errors:?}");
    let sun = times["sun_path"]["sun"].as_array().unwrap();
    // DTU Lyngby at the March equinox noon: about 90 − 55.8 ≈ 34° up, in the South.
    assert!((sun[0].as_f64().unwrap() - 34.0).abs() < 1.5, "{sun:?}");
    assert!((sun[1].as_f64().unwrap() - 180.0).abs() < 10.0, "{sun:?}");
    // A full frame of this view (not the quick first look, which the film does not hold),
    // then a saved scene with tone-mapping parameters.
    loop {
        match tokio::time::timeout(Duration::from_secs(60), ws.next()).await {
            Ok(Some(Ok(Message::Binary(b)))) if b[8] == 4 && b[24] & 1 == 0 => break,
            Ok(Some(Ok(Message::Text(t)))) => assert!(!t.contains("\"error\""), "{t}"),
            Ok(Some(Ok(_))) => {}
            other => panic!("no frame of view 4: {other:?}"),
        }
    }
    let save = serde_json::json!({"type": "save", "what": "scene", "operator": "ward1997", "params": {"ceiling": "linear", "bins": 40}, "exposure_ev": 0.0, "gamma18": false});
    send_text(&mut ws, save.to_string()).await;
    let (saved, errors) = until(&mut ws, "saved").await;
    assert!(errors.is_empty(), "{errors:?}");
    let file = run
        .dir
        .path()
        .join("scene")
        .join(saved["file"].as_str().unwrap());
    let scene = heliodon::Scene::load(&file).unwrap();
    let desc = scene.description();
    assert_eq!(desc.tonemap.operator, "ward1997");
    assert_eq!(desc.tonemap.params["ceiling"].as_str(), Some("linear"));
    let sky = &desc.sky;
    assert_eq!(sky.aerosol.as_deref(), Some("maritime"));
    assert_eq!(sky.aerosol_optical_depth, Some(0.3));
    assert_eq!(desc.camera.look_at, [0.2, 0.3, 0.0]);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_pan_moves_the_image() {
    let run = start().await;
    let mut ws = connect(&run, Some(&origin(&run)), &run.token)
        .await
        .unwrap();
    let hello = next_text(&mut ws).await.unwrap();
    let mut params = hello["params"].clone();
    // The first full-size frame of a generation (a quick look is smaller).
    async fn full(ws: &mut Socket, generation: u32) -> Vec<u8> {
        loop {
            let (words, bytes) = next_frame(ws).await;
            if words[1] == generation && words[5] & 1 == 0 {
                return bytes;
            }
        }
    }
    send_text(&mut ws, view(1, &params)).await;
    let still = full(&mut ws, 1).await;
    params["camera"]["pan"] = serde_json::json!([0.6, 0.0, 0.0]);
    send_text(&mut ws, view(2, &params)).await;
    let panned = full(&mut ws, 2).await;
    assert_eq!(still.len(), panned.len());
    let differ = still[32..]
        .iter()
        .zip(&panned[32..])
        .filter(|(a, b)| a != b)
        .count();
    assert!(
        differ > still.len() / 10,
        "{differ} of {} bytes differ",
        still.len()
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_day_renders_in_the_background_and_its_video_is_served_by_id() {
    let run = start().await;
    let mut ws = connect(&run, Some(&origin(&run)), &run.token)
        .await
        .unwrap();
    let hello = next_text(&mut ws).await.unwrap();
    send_text(&mut ws, view(1, &hello["params"])).await;
    let day = serde_json::json!({"type": "render_day", "width": 16, "frames": 3, "spp": 1});
    send_text(&mut ws, day.to_string()).await;
    let (started, errors) = until(&mut ws, "day_started").await;
    assert!(errors.is_empty(), "{errors:?}");
    assert_eq!(started["frames"], 3);
    // One at a time.
    send_text(&mut ws, day.to_string()).await;
    let (done, errors) = until(&mut ws, "day_done").await;
    assert!(
        errors
            .iter()
            .any(|e| e["message"].as_str().unwrap().contains("already")),
        "{errors:?}"
    );
    let folder = run.dir.path().join("scene");
    let file = folder.join(done["file"].as_str().unwrap());
    assert_eq!(file, folder.join("scene-day-1").join("day.mp4"));
    let mp4 = std::fs::read(&file).unwrap();
    assert_eq!(&mp4[4..8], b"ftyp", "an MP4");
    let id = done["video"].as_u64().unwrap();
    let cookie = format!("heliodon_token_{}={}", run.addr.port(), run.token);
    let (status, body) = http(
        run.addr,
        &format!("/video/{id}.mp4"),
        &[("Cookie", &cookie)],
    )
    .await;
    assert_eq!(status, 200);
    assert!(body.contains("video/mp4"));
    let (status, _) = http(run.addr, &format!("/video/{id}.mp4"), &[]).await;
    assert_eq!(status, 401, "the token is needed");
    for other in ["7", "..%2F..%2Fsecret.hdr", "-1", "scene.toml"] {
        let (status, _) = http(run.addr, &format!("/video/{other}"), &[("Cookie", &cookie)]).await;
        assert_eq!(status, 404, "{other}");
    }
    // A second day, cancelled once it has written a frame: it stops, says so and removes
    // what it wrote, its folder too; the first day's stays.
    let day = serde_json::json!({"type": "render_day", "width": 64, "frames": 96, "spp": 1});
    send_text(&mut ws, day.to_string()).await;
    until(&mut ws, "day_started").await;
    let second = folder.join("scene-day-2");
    while !second.join("day_0000.json").exists() {
        tokio::time::sleep(std::time::Duration::from_millis(10)).await;
    }
    assert!(second.join("day_0000.png").is_file());
    send_text(
        &mut ws,
        serde_json::json!({"type": "cancel_day"}).to_string(),
    )
    .await;
    let (cancelled, _) = until(&mut ws, "day_cancelled").await;
    assert_eq!(cancelled["folder"], "scene-day-2");
    assert_eq!(cancelled["removed"], true);
    assert!(!second.exists(), "the cancelled day's frames are removed");
    assert!(file.is_file(), "the finished day is kept");
}
