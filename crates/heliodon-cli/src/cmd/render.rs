//! `heliodon render SCENE.toml`: parse the flags, run the library's [`Sequence`], report.

use heliodon::{
    ExposureMode, FrameRange, HoldoutMode, Progress, RenderOptions, Scene, Sequence,
    SequenceOptions, Shard,
};
use serde_json::json;

use crate::cli::{ExposureModeArg, HoldoutArg, RenderArgs};
use crate::report::{facade, input_error, print_json, progress_bar, warn};

pub fn run(args: &RenderArgs) -> anyhow::Result<()> {
    if let Some(n) = args.threads {
        if n == 0 || n > 1024 {
            return Err(input_error(format!("--threads {n} is outside [1, 1024]")));
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .map_err(|e| anyhow::anyhow!("setting up the thread pool: {e}"))?;
    }
    if args.frames.is_some() {
        warn("--frames is deprecated for render: call it --frame-range (the same A..B)");
    }
    let frames = match args.frame_range.as_ref().or(args.frames.as_ref()) {
        Some(text) => Some(text.parse::<FrameRange>().map_err(facade)?),
        None => None,
    };
    let shard = match &args.shard {
        Some(text) => Some(text.parse::<Shard>().map_err(facade)?),
        None => Shard::from_env(|name| std::env::var(name).ok()).map_err(facade)?,
    };
    // The scene is always loaded and checked first, whatever is on disk.
    let mut scene = Scene::load(&args.scene).map_err(facade)?;
    if let Some(name) = &args.light_sampler {
        scene.set_light_sampler(name).map_err(facade)?;
    }
    for w in scene.warnings() {
        warn(w);
    }
    let options = SequenceOptions {
        render: RenderOptions {
            spp: args.spp,
            seed: args.seed,
            mis: !args.no_mis,
            holdout: match args.holdout {
                HoldoutArg::Differential => HoldoutMode::Differential,
                HoldoutArg::Lecture => HoldoutMode::Lecture,
            },
            lecture_estimator: args.lecture_estimator,
            terminator_fix: !args.no_terminator_fix,
            preview: args.preview,
            denoise: args.denoise,
            adaptive_error: args.adaptive,
            spread: args.spread,
            splits: args.splits,
            light_samples: args.light_samples,
        },
        frames,
        shard,
        force: args.force,
        exposure_mode: args.exposure_mode.map(|m| match m {
            ExposureModeArg::Sequence => ExposureMode::Sequence,
            ExposureModeArg::PerFrame => ExposureMode::PerFrame,
        }),
        ev100: args.ev100,
        output: args.output.clone(),
        mkdir: args.mkdir,
    };
    let sequence = Sequence::new(&scene, options).map_err(facade)?;
    if args.assemble {
        let made = sequence.assemble().map_err(facade)?;
        if args.json {
            return print_json(&json!({
                "sheet": made.sheet.display().to_string(),
                "animation": made.animation.display().to_string(),
                "video": made.video.display().to_string(),
            }));
        }
        eprintln!(
            "assembled {}, {} and {}",
            made.sheet.display(),
            made.animation.display(),
            made.video.display()
        );
        return Ok(());
    }
    let bar = progress_bar(0, "render");
    let report = sequence
        .run(&|event| match event {
            Progress::Planned { rows } => bar.set_length(rows),
            Progress::Row => bar.inc(1),
            Progress::FrameDone { .. } => {}
        })
        .map_err(facade)?;
    bar.finish_and_clear();
    let rendered: Vec<_> = report.frames.iter().filter(|f| !f.reused).collect();
    let reused = report.frames.len() - rendered.len();
    let s = &report.settings;
    if args.json {
        print_json(&json!({
            "scene": args.scene.display().to_string(),
            "width": s.width,
            "height": s.height,
            "spp": s.spp,
            "denoise": report.refinement.denoise,
            "adaptive_error": report.refinement.adaptive.map(|a| a.relative_error),
            "spread": report.refinement.spread,
            "splits": s.splits,
            "light_samples": s.light_samples,
            "max_depth": s.max_depth,
            "shard": shard.map(|s| s.to_string()),
            "exposure_ev100": report.exposure.map(|m| m.ev100()),
            "frames_rendered": rendered.iter().map(|f| json!({
                "frame": f.info.index,
                "time": f.info.time.map(|t| t.to_rfc3339()),
                "sun_direction": f.sun_direction,
                "seconds": f.seconds,
                "discarded_samples": f.discarded_samples,
                "mean_spp": f.mean_spp,
                "output": f.png.display().to_string(),
            })).collect::<Vec<_>>(),
            "frames_reused": reused,
            "sheet": report.assembled.as_ref().map(|a| a.sheet.display().to_string()),
            "animation": report.assembled.as_ref().map(|a| a.animation.display().to_string()),
            "video": report.assembled.as_ref().map(|a| a.video.display().to_string()),
            "seconds": report.seconds,
        }))
    } else {
        let first = report
            .frames
            .first()
            .map(|f| f.png.display().to_string())
            .unwrap_or_default();
        eprintln!(
            "rendered {} frame(s) ({reused} up to date) at {}×{}, {} spp, in {:.1} s → {first}",
            rendered.len(),
            s.width,
            s.height,
            s.spp,
            report.seconds,
        );
        if let Some(a) = &report.assembled {
            eprintln!(
                "sheet {}, animation {}, video {}",
                a.sheet.display(),
                a.animation.display(),
                a.video.display()
            );
        }
        Ok(())
    }
}
