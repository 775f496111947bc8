//! Fuzzes the scene-file parser and the scene build that follows it: any text must give a
//! scene or a one-line error, never a panic, a hang or an unbounded allocation. Mesh files are
//! looked up in a folder that does not exist, so only the parser and the analytic shapes are
//! exercised.
#![no_main]

use heliodon_render::scene::build::build_static;
use heliodon_render::scene::description::parse;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match parse(text) {
        Ok(scene) => {
            let _ = build_static(&scene, std::path::Path::new("/nonexistent-heliodon-fuzz"));
        }
        Err(err) => {
            let message = err.to_string();
            assert!(!message.contains('\n'), "a parse error is one line: {message}");
        }
    }
});
