//! A scene file, loaded and checked, and its frames rendered one at a time.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

use chrono::{DateTime, FixedOffset};
use heliodon_image::RgbImage;
use heliodon_render::cpu::ProgressiveFilm;
use heliodon_render::denoise::{denoise, DenoiseOptions};
use heliodon_render::integrator::{
    render, render_adaptive, render_spread, AdaptiveSampling, EnvironmentEstimator, HoldoutMode,
    RenderScene, RenderSettings, SPREAD_CAP,
};
use heliodon_render::lights::local::LightSampler;
use heliodon_render::scene::build::{
    build_lights, build_lights_with, build_static, film_filter, FrameLights, LightDetail,
};
use heliodon_render::scene::description::{parse, ExposureMode, SceneDescription, MAX_SCENE_BYTES};

use crate::display::ToneMap;
use crate::error::{failed, input, Result};
use crate::moment::{DaySpan, Moment};
use crate::place::{parse_time, Place};
use crate::spec::{ADAPTIVE_ERROR, LIGHT_SAMPLES, MAX_DEPTH, SPLITS, SPP};

/// One frame of a scene: its number, the time it shows and its label.
#[derive(Clone, Debug, PartialEq)]
pub struct FrameInfo {
    /// 0-based frame number.
    pub index: usize,
    /// The civil time the frame shows; `None`: the scene's own `[sun]` (no animation).
    pub time: Option<DateTime<FixedOffset>>,
}

impl FrameInfo {
    /// `2026-03-20 06:44 +01:00`, or `frame 3` without a time: the contact sheet's label.
    pub fn label(&self) -> String {
        match self.time {
            Some(t) => t.format("%Y-%m-%d %H:%M %:z").to_string(),
            None => format!("frame {}", self.index),
        }
    }
}

/// How a frame is sampled: everything of a render that is not in the scene file.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderOptions {
    /// Samples per pixel instead of `[film] spp`.
    pub spp: Option<u32>,
    /// Random seed instead of `[film] seed`.
    pub seed: Option<u64>,
    /// Multiple importance sampling (off: light sampling only, to compare).
    pub mis: bool,
    /// Holdout shading.
    pub holdout: HoldoutMode,
    /// The lecture's environment estimator with this many directions instead of importance
    /// sampling.
    pub lecture_estimator: Option<u32>,
    /// Hanika's shadow-terminator fix.
    pub terminator_fix: bool,
    /// A quick look: half the width and height, at most 4 samples per pixel, no splitting
    /// (one path and one light sample a sample).
    pub preview: bool,
    /// Denoise every frame (also on with `[film] denoise = true`).
    pub denoise: bool,
    /// Adaptive sampling's relative error instead of `[film] adaptive_error`.
    pub adaptive_error: Option<f64>,
    /// Spread the samples by noise (also on with `[film] spread = true`).
    pub spread: bool,
    /// Paths each camera sample continues from its first hit instead of `[film] splits`.
    pub splits: Option<u32>,
    /// Light samples at a camera ray's hit instead of `[film] light_samples`.
    pub light_samples: Option<u32>,
}

/// What is done beyond plain sampling: adaptive sampling and denoising, from the scene's
/// `[film]` and the [`RenderOptions`].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Refinement {
    /// Denoise the radiance ([`heliodon_render::denoise::denoise`], default options).
    pub denoise: bool,
    /// Adaptive sampling up to the settings' spp.
    pub adaptive: Option<AdaptiveSampling>,
    /// Spread sampling: the settings' spp is the mean a pixel takes
    /// ([`heliodon_render::integrator::render_spread`]).
    pub spread: bool,
}

impl Default for RenderOptions {
    fn default() -> Self {
        RenderOptions {
            spp: None,
            seed: None,
            mis: true,
            holdout: HoldoutMode::Differential,
            lecture_estimator: None,
            terminator_fix: true,
            preview: false,
            denoise: false,
            adaptive_error: None,
            spread: false,
            splits: None,
            light_samples: None,
        }
    }
}

/// A rendered frame: the layers and what made them.
pub struct Frame {
    /// Which frame.
    pub info: FrameInfo,
    /// RGB radiance, W·m⁻²·sr⁻¹ (linear Rec. 709).
    pub radiance: RgbImage,
    /// Coverage of the synthetic (non-holdout) objects in [0, 1], grey.
    pub alpha: RgbImage,
    /// The shadow matte over holdouts (`L_with / L_without`), when the scene has holdouts.
    pub shadow: Option<RgbImage>,
    /// Direction towards the sun in the scene frame, if there is a sun.
    pub sun_direction: Option<[f32; 3]>,
    /// Samples discarded because they were not finite.
    pub discarded_samples: u64,
    /// Mean samples a pixel took (the spp, or fewer with adaptive sampling).
    pub mean_spp: f64,
    /// With adaptive or spread sampling, the samples each pixel took over the most it could
    /// (the spp with adaptive sampling, four times it with spread sampling), grey in [0, 1].
    pub samples: Option<RgbImage>,
}

/// A `width × height` grey image of `values`, row-major (a layer written as a PNG).
fn grey_image(width: u32, height: u32, values: impl Iterator<Item = f32>) -> RgbImage {
    let mut image = RgbImage::new(width, height);
    for (px, v) in image.data_mut().chunks_exact_mut(3).zip(values) {
        px.fill(v);
    }
    image
}

/// A frame's lights (sun, sky, environment), built by [`Scene::lights_builder`].
pub struct Lights(FrameLights);

/// What a frame's lights depend on: nothing for an environment map (`None`), the frame's
/// time for a sky and sun (`None` for the scene's own `[sun]`).
type LightsKey = Option<DateTime<FixedOffset>>;

/// The full lights a [`Scene`]'s render scene holds: whose they are, and where their sun is.
#[derive(Clone, Copy)]
struct HeldLights {
    key: LightsKey,
    /// [`FrameLights::sun_direction`], scene frame.
    sun_direction: Option<[f32; 3]>,
}

/// A loaded scene: parsed, every key checked, meshes read, frames resolved.
pub struct Scene {
    desc: SceneDescription,
    path: Option<PathBuf>,
    base: PathBuf,
    render_scene: Mutex<RenderScene>,
    /// Whose full lights `render_scene` holds (`None`: preview lights, or lights installed
    /// by [`Scene::set_lights`]), so that [`Scene::render_with`] builds a frame's lights
    /// only when they differ: once for a scene lit by an environment map, whose lights do
    /// not depend on time, and not again for frame 0 right after loading. Locked only
    /// while `render_scene` is.
    held_lights: Mutex<Option<HeldLights>>,
    has_holdout: bool,
    /// Direction towards the sun of frame 0's lights, scene frame (the sky's, or the one
    /// found in the environment map).
    sun_direction: Option<[f32; 3]>,
    frames: Vec<FrameInfo>,
    tonemap: ToneMap,
    output: PathBuf,
    inputs: Vec<PathBuf>,
    warnings: Vec<String>,
}

impl Scene {
    /// Reads and checks the scene file at `path` (paths inside are relative to it).
    pub fn load(path: impl AsRef<Path>) -> Result<Scene> {
        let path = path.as_ref();
        let in_file = |e: &dyn std::fmt::Display| input(format!("{}: {e}", path.display()));
        // A regular file of at most MAX_SCENE_BYTES, UTF-8 (heliodon-fs names the problem).
        let text = heliodon_fs::read_to_string(path, MAX_SCENE_BYTES).map_err(input)?;
        let base = path.parent().unwrap_or(Path::new("")).to_path_buf();
        let mut scene = Scene::from_toml_str(&text, &base).map_err(|e| in_file(&e))?;
        scene.path = Some(path.to_path_buf());
        scene.inputs.push(path.to_path_buf());
        Ok(scene)
    }

    /// Parses and checks scene TOML; `base` is the folder its paths are relative to.
    pub fn from_toml_str(text: &str, base: impl AsRef<Path>) -> Result<Scene> {
        Scene::from_toml_str_with(text, base, LightDetail::Full)
    }

    /// [`Scene::from_toml_str`] holding frame 0's lights at `detail`:
    /// [`LightDetail::Preview`] loads in milliseconds for a quick first look
    /// ([`Scene::render_pass`]), the full lights following through
    /// [`Scene::lights_builder`] and [`Scene::set_lights`] (`heliodon view`).
    /// [`Scene::render_with`] builds its frame's full lights either way.
    pub fn from_toml_str_with(
        text: &str,
        base: impl AsRef<Path>,
        detail: LightDetail,
    ) -> Result<Scene> {
        let base = base.as_ref().to_path_buf();
        let desc = parse(text).map_err(|e| input(one_line(&e.to_string())))?;
        let mut warnings = desc.deprecations();
        let params = desc.tonemap.param_strings();
        let params: Vec<(&str, &str)> = params
            .iter()
            .map(|(k, v)| (k.as_str(), v.as_str()))
            .collect();
        let tonemap = ToneMap::new(&desc.tonemap.operator, &params, desc.tonemap.exposure)?;
        let (frames, span_warnings) = frames(&desc)?;
        warnings.extend(span_warnings);
        if frames.len() > 1
            && desc.tonemap.exposure_mode == ExposureMode::Sequence
            && !tonemap.holds_exposure()
        {
            // The same message map_at gives, before any rendering.
            let probe = crate::display::Meter::from_ev100(0.0)?;
            tonemap.at_meter(&probe, &RgbImage::new(1, 1))?;
        }
        if let Some(ev) = desc.tonemap.ev100 {
            crate::spec::EV100.check(ev)?;
        }
        let output = base.join(&desc.film.output);
        let ext = extension(&output);
        if !["exr", "hdr", "pfm", "png"].contains(&ext.as_str()) {
            return Err(input(format!(
                "film.output: '{}' must end in .exr, .hdr, .pfm or .png",
                desc.film.output
            )));
        }
        SPP.check_count(u64::from(desc.film.spp))?;
        SPLITS.check_count(u64::from(desc.film.splits))?;
        LIGHT_SAMPLES.check_count(u64::from(desc.film.light_samples))?;
        MAX_DEPTH.check_count(u64::from(desc.film.max_depth))?;
        let stat = build_static(&desc, &base).map_err(input)?;
        // The lights of the first frame: checks the sky, sun and environment keys now.
        let lights = build_lights_with(&desc, &base, frames[0].time, detail).map_err(input)?;
        let has_holdout = stat.holdout.iter().any(|&h| h);
        let sun_direction = lights.sun_direction.map(|d| [d.x, d.y, d.z]);
        let mut inputs: Vec<PathBuf> = desc
            .shapes
            .iter()
            .filter_map(|s| s.file.as_ref().map(|f| base.join(f)))
            .collect();
        if let Some(env) = &desc.environment {
            inputs.push(base.join(&env.file));
            if matches!(
                extension(&base.join(&env.file)).as_str(),
                "png" | "jpg" | "jpeg"
            ) {
                warnings.push(format!(
                    "environment.file '{}' is an 8-bit display image, not radiance: the lighting is only as bright as its encoding",
                    env.file
                ));
            }
        }
        Ok(Scene {
            render_scene: Mutex::new(RenderScene {
                geometry: stat.geometry,
                materials: stat.materials,
                holdout: stat.holdout,
                camera: stat.camera,
                environment: lights.environment,
                background: lights.background,
                sun: lights.sun,
                lights: stat.lights,
            }),
            held_lights: Mutex::new((detail == LightDetail::Full).then(|| HeldLights {
                key: lights_key(&desc, frames[0].time),
                sun_direction,
            })),
            desc,
            path: None,
            base,
            has_holdout,
            sun_direction,
            frames,
            tonemap,
            output,
            inputs,
            warnings,
        })
    }

    /// Direction towards the sun of the first frame's lights in the scene frame (unit
    /// vector; `None` without a sun): the sky model's sun, or the sun found in the
    /// environment map (heliodon-envmap's `find_sun`, after the map's rotation).
    pub fn sun_direction(&self) -> Option<[f32; 3]> {
        self.sun_direction
    }

    /// The frames: one, or the animation's.
    pub fn frames(&self) -> &[FrameInfo] {
        &self.frames
    }

    /// Chooses the local lights by the light sampler `name` (`power` or `nearby`, as the
    /// scene file's `[film] light_sampler` and the command line's `--light-sampler` spell
    /// it) for the renders from now on, instead of the scene file's. The description takes
    /// the name too, so a sequence's frame fingerprints and a saved scene follow it.
    pub fn set_light_sampler(&mut self, name: &str) -> Result<()> {
        let sampler = LightSampler::from_name(name).ok_or_else(|| {
            input(format!(
                "film.light_sampler (--light-sampler): unknown light sampler {name:?} (known: {})",
                LightSampler::NAMES.join(", ")
            ))
        })?;
        self.render_scene
            .lock()
            .map_err(|_| crate::error::Error::Failed("a previous render panicked".into()))?
            .lights
            .set_sampler(sampler);
        self.desc.film.light_sampler = Some(sampler.name().to_string());
        Ok(())
    }

    /// The light sampler's name ([`Scene::set_light_sampler`]).
    pub fn light_sampler(&self) -> Result<&'static str> {
        Ok(self
            .render_scene
            .lock()
            .map_err(|_| crate::error::Error::Failed("a previous render panicked".into()))?
            .lights
            .sampler()
            .name())
    }

    /// Warnings found while loading (deprecated keys, a span without sunrise), one line each.
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// The parsed scene file.
    pub fn description(&self) -> &SceneDescription {
        &self.desc
    }

    /// The scene file, when loaded from one.
    pub fn path(&self) -> Option<&Path> {
        self.path.as_deref()
    }

    /// `[film] output`, relative to the current directory.
    pub fn output(&self) -> &Path {
        &self.output
    }

    /// The scene's tone mapping.
    pub fn tonemap(&self) -> &ToneMap {
        &self.tonemap
    }

    /// Whether the scene has holdouts (and so a shadow layer).
    pub fn has_holdout(&self) -> bool {
        self.has_holdout
    }

    /// The files the scene reads: the scene file, meshes, the environment map.
    pub fn inputs(&self) -> &[PathBuf] {
        &self.inputs
    }

    /// The sampling settings `options` give this scene's film.
    pub fn settings(&self, options: &RenderOptions) -> Result<RenderSettings> {
        let f = &self.desc.film;
        let spp = match options.spp {
            Some(n) => SPP.check_count(u64::from(n))? as u32,
            None => f.spp,
        };
        let environment_estimator = match options.lecture_estimator {
            Some(n) if (1..=4096).contains(&n) => EnvironmentEstimator::Lecture { directions: n },
            Some(n) => {
                return Err(input(format!(
                    "--lecture-estimator {n} is outside [1, 4096]"
                )))
            }
            None => EnvironmentEstimator::ImportanceSampled,
        };
        let mut s = RenderSettings {
            width: f.width,
            height: f.height,
            spp,
            max_depth: f.max_depth,
            seed: options.seed.unwrap_or(f.seed),
            mis: options.mis,
            holdout: options.holdout,
            environment_estimator,
            terminator_fix: options.terminator_fix,
            rr_depth: RenderSettings::default().rr_depth,
            filter: film_filter(f).map_err(input)?,
            splits: match options.splits {
                Some(n) => SPLITS.check_count(u64::from(n))? as u32,
                None => f.splits,
            },
            light_samples: match options.light_samples {
                Some(n) => LIGHT_SAMPLES.check_count(u64::from(n))? as u32,
                None => f.light_samples,
            },
        };
        if options.preview {
            s.width = (s.width / 2).max(1);
            s.height = (s.height / 2).max(1);
            s.spp = s.spp.min(4);
            s.splits = 1;
            s.light_samples = 1;
        }
        Ok(s)
    }

    /// The adaptive sampling and denoising of `options` and `[film]` (the options win),
    /// range-checked.
    pub fn refinement(&self, options: &RenderOptions) -> Result<Refinement> {
        let f = &self.desc.film;
        let adaptive = match options.adaptive_error.or(f.adaptive_error) {
            Some(e) => Some(AdaptiveSampling {
                relative_error: ADAPTIVE_ERROR.check(e)? as f32,
                ..AdaptiveSampling::default()
            }),
            None => None,
        };
        let spread = options.spread || f.spread;
        if spread && adaptive.is_some() {
            return Err(crate::error::input(
                "film.spread (--spread) and film.adaptive_error (--adaptive) cannot be used \
                 together: spread sampling spends a mean spp, adaptive sampling stops at an error"
                    .to_string(),
            ));
        }
        Ok(Refinement {
            denoise: options.denoise || f.denoise,
            adaptive,
            spread,
        })
    }

    /// Renders frame `index` with `options`.
    pub fn render_frame(&self, index: usize, options: &RenderOptions) -> Result<Frame> {
        let settings = self.settings(options)?;
        let refinement = self.refinement(options)?;
        self.render_with(index, &settings, &refinement, &|_| {})
    }

    /// Renders frame `index` with explicit sampling `settings` and `refinement`; `progress`
    /// is called with each finished row (from worker threads).
    pub fn render_with(
        &self,
        index: usize,
        settings: &RenderSettings,
        refinement: &Refinement,
        progress: &(dyn Fn(u32) + Sync),
    ) -> Result<Frame> {
        let info = self
            .frames
            .get(index)
            .ok_or_else(|| {
                input(format!(
                    "frame {index}: the scene has frames 0..{}",
                    self.frames.len() - 1
                ))
            })?
            .clone();
        let poisoned = || crate::error::Error::Failed("a previous render panicked".into());
        let mut scene = self.render_scene.lock().map_err(|_| poisoned())?;
        let mut held = self.held_lights.lock().map_err(|_| poisoned())?;
        let key = lights_key(&self.desc, info.time);
        let sun_direction = match *held {
            Some(h) if h.key == key => h.sun_direction,
            _ => {
                let lights = build_lights(&self.desc, &self.base, info.time).map_err(input)?;
                scene.environment = lights.environment;
                scene.background = lights.background;
                scene.sun = lights.sun;
                let sun_direction = lights.sun_direction.map(|d| [d.x, d.y, d.z]);
                *held = Some(HeldLights { key, sun_direction });
                sun_direction
            }
        };
        drop(held);
        // Adaptive and spread sampling: the samples each pixel took, and the most it could.
        let (mut out, counts) = match &refinement.adaptive {
            Some(adaptive) => {
                let (out, counts) = render_adaptive(&scene, settings, adaptive, progress);
                (out, Some((counts, settings.spp)))
            }
            None if refinement.spread => {
                let (out, counts) = render_spread(&scene, settings, progress);
                (out, Some((counts, settings.spp.saturating_mul(SPREAD_CAP))))
            }
            None => (render(&scene, settings, progress), None),
        };
        let mean_spp = counts
            .as_ref()
            .map_or(f64::from(settings.spp), |(counts, _)| {
                let total: u64 = counts.iter().map(|&n| u64::from(n)).sum();
                total as f64 / counts.len().max(1) as f64
            });
        drop(scene);
        if refinement.denoise {
            out.image = denoise(&out, &DenoiseOptions::default())
                .map_err(|e| crate::error::Error::Failed(e.to_string()))?;
        }
        let (w, h) = (out.image.width(), out.image.height());
        let alpha = grey_image(w, h, out.alpha.iter().copied());
        let samples = counts.map(|(counts, cap)| {
            grey_image(w, h, counts.iter().map(|&n| n as f32 / cap.max(1) as f32))
        });
        Ok(Frame {
            info,
            radiance: out.image,
            alpha,
            shadow: self.has_holdout.then_some(out.shadow),
            sun_direction,
            discarded_samples: out.discarded_samples,
            mean_spp,
            samples,
        })
    }

    /// Moves the camera to `position` (scene units), still looking at `[camera] look_at`,
    /// for every render after: an orbiting viewer moves the camera without loading the
    /// scene or building its lights again (`heliodon view`).
    pub fn move_camera(&mut self, position: [f32; 3]) -> Result<()> {
        let c = &self.desc.camera;
        let f = &self.desc.film;
        let camera = heliodon_render::camera::Camera::look_at(
            glam::Vec3A::from(position),
            glam::Vec3A::from(c.look_at),
            glam::Vec3A::from(c.up),
            c.fov_deg,
            f.width as f32 / f.height as f32,
        )
        .map_err(|e| input(format!("camera.position: {e}")))?;
        self.render_scene
            .get_mut()
            .map_err(|_| crate::error::Error::Failed("a previous render panicked".into()))?
            .camera = camera;
        self.desc.camera.position = position;
        Ok(())
    }

    /// Moves the camera to `position` looking at `look_at` (scene units; `[camera] up` and
    /// the field of view kept), for every render after: a viewer that orbits and pans
    /// moves the camera without loading the scene again (`heliodon view`).
    pub fn aim_camera(&mut self, position: [f32; 3], look_at: [f32; 3]) -> Result<()> {
        let c = &self.desc.camera;
        let f = &self.desc.film;
        let camera = heliodon_render::camera::Camera::look_at(
            glam::Vec3A::from(position),
            glam::Vec3A::from(look_at),
            glam::Vec3A::from(c.up),
            c.fov_deg,
            f.width as f32 / f.height as f32,
        )
        .map_err(|e| input(format!("camera: {e}")))?;
        self.render_scene
            .get_mut()
            .map_err(|_| crate::error::Error::Failed("a previous render panicked".into()))?
            .camera = camera;
        self.desc.camera.position = position;
        self.desc.camera.look_at = look_at;
        Ok(())
    }

    /// Renders `settings` under the lights the scene holds now (frame 0's, built when the
    /// scene was loaded, or those of the last [`Scene::render_with`]) without building them
    /// again: one pass of a progressive render, which the caller accumulates over passes
    /// with different seeds (`heliodon view`). RGB radiance, W·m⁻²·sr⁻¹.
    pub fn render_pass(&self, settings: &RenderSettings) -> Result<RgbImage> {
        let scene = self
            .render_scene
            .lock()
            .map_err(|_| crate::error::Error::Failed("a previous render panicked".into()))?;
        Ok(render(&scene, settings, &|_| {}).image)
    }

    /// A job that builds frame 0's lights at `detail`, to run on another thread while
    /// this scene renders (an atmosphere's sky-view table takes a few hundred
    /// milliseconds); [`Scene::set_lights`] installs them.
    pub fn lights_builder(&self, detail: LightDetail) -> impl FnOnce() -> Result<Lights> + Send {
        let (desc, base) = (self.desc.clone(), self.base.clone());
        let time = self.frames[0].time;
        move || {
            build_lights_with(&desc, &base, time, detail)
                .map(Lights)
                .map_err(input)
        }
    }

    /// Lights the scene with `lights` for every [`Scene::render_pass`] and
    /// [`Scene::render_progressive_pass`] after (from [`Scene::lights_builder`] of this
    /// scene).
    pub fn set_lights(&mut self, lights: Lights) -> Result<()> {
        let scene = self
            .render_scene
            .get_mut()
            .map_err(|_| crate::error::Error::Failed("a previous render panicked".into()))?;
        scene.environment = lights.0.environment;
        scene.background = lights.0.background;
        scene.sun = lights.0.sun;
        *self
            .held_lights
            .get_mut()
            .map_err(|_| crate::error::Error::Failed("a previous render panicked".into()))? = None;
        Ok(())
    }

    /// Adds the next pass (one sample per pixel, sample index [`ProgressiveFilm::samples`]
    /// of every pixel's stream) of `film` under the lights the scene holds now, as
    /// [`Scene::render_pass`] does. After `n` passes the film's image equals
    /// [`Scene::render_with`] of the same settings with `spp = n` and no
    /// [`Refinement`] bit for bit, so an interactive view saved with its spp renders again
    /// exactly (`heliodon view`'s "Save scene"). `stop` is asked before every row, from the
    /// render threads: once it says true the pass is abandoned, the film cleared and
    /// `Ok(false)` returned (a viewer's view changed).
    pub fn render_progressive_pass(
        &self,
        film: &mut ProgressiveFilm,
        stop: &(dyn Fn() -> bool + Sync),
    ) -> Result<bool> {
        let scene = self
            .render_scene
            .lock()
            .map_err(|_| crate::error::Error::Failed("a previous render panicked".into()))?;
        Ok(film.add_pass(&scene, stop))
    }

    /// The true elevation of the sun's centre in frame `index`, degrees, when the scene
    /// places the sun by place and time; else by its angles; `None` without a sun.
    pub fn sun_elevation_deg(&self, index: usize) -> Option<f64> {
        let sun = self.desc.sun.as_ref()?;
        if let Some(z) = sun.zenith_deg {
            return Some(90.0 - z);
        }
        let place = place(&self.desc).ok()??;
        let time = match self.frames.get(index)?.time {
            Some(t) => t,
            None => parse_time("sun.time", sun.time.as_deref()?).ok()?,
        };
        Some(90.0 - place.sun(time).ok()?.zenith.to_degrees())
    }
}

/// The lowercase extension of `path`.
pub(crate) fn extension(path: &Path) -> String {
    path.extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default()
}

/// The [`LightsKey`] of a frame at `time` ([`FrameInfo::time`]).
fn lights_key(desc: &SceneDescription, time: Option<DateTime<FixedOffset>>) -> LightsKey {
    if desc.environment.is_some() {
        None
    } else {
        time
    }
}

/// toml's multi-line error as one line (its first), with the caret line dropped.
fn one_line(message: &str) -> String {
    let mut lines = message.lines().filter(|l| !l.trim().is_empty());
    let first = lines.next().unwrap_or("invalid TOML").trim().to_string();
    let last = message
        .lines()
        .rev()
        .find(|l| !l.trim().is_empty() && !l.trim_start().starts_with('|') && !l.contains('^'))
        .map(str::trim)
        .unwrap_or("");
    if last.is_empty() || last == first {
        first
    } else {
        let cut: String = last.chars().take(200).collect();
        format!("{first}: {cut}")
    }
}

/// The `[sun]` place, when it is given by latitude and longitude.
fn place(desc: &SceneDescription) -> Result<Option<Place>> {
    let Some(sun) = &desc.sun else {
        return Ok(None);
    };
    let (Some(lat), Some(lon)) = (sun.latitude_deg, sun.longitude_deg) else {
        return Ok(None);
    };
    let mut place = Place::new(lat, lon)?;
    if let Some(time) = &sun.time {
        place = place.with_utc_offset(*parse_time("sun.time", time)?.offset());
    }
    Ok(Some(place))
}

/// The frames of the scene and the warnings of its span.
fn frames(desc: &SceneDescription) -> Result<(Vec<FrameInfo>, Vec<String>)> {
    let Some(anim) = &desc.animation else {
        return Ok((
            vec![FrameInfo {
                index: 0,
                time: None,
            }],
            Vec::new(),
        ));
    };
    let moment = |key: &str, text: &str| -> Result<Moment> {
        text.parse::<Moment>()
            .map_err(|e| input(format!("{key}: {e}")))
    };
    let start = moment("animation.start", &anim.start)?;
    let end = moment("animation.end", &anim.end)?;
    let place = place(desc)?;
    let date = match desc.sun.as_ref().and_then(|s| s.time.as_ref()) {
        Some(t) => Some(parse_time("sun.time", t)?.date_naive()),
        None => None,
    };
    let span = DaySpan::new(place.as_ref(), date, &start, &end, anim.frames).map_err(|e| {
        input(format!(
            "animation: {}",
            e.to_string().trim_start_matches("animation: ")
        ))
    })?;
    let frames = span
        .times()
        .into_iter()
        .enumerate()
        .map(|(index, t)| FrameInfo {
            index,
            time: Some(t),
        })
        .collect();
    Ok((frames, span.warnings))
}

/// `path` made absolute and free of links where it exists (its folder, when only that does).
pub(crate) fn canonical(path: &Path) -> PathBuf {
    if let Ok(p) = path.canonicalize() {
        return p;
    }
    match (path.parent(), path.file_name()) {
        (Some(parent), Some(name)) => canonical(if parent.as_os_str().is_empty() {
            Path::new(".")
        } else {
            parent
        })
        .join(name),
        _ => path.to_path_buf(),
    }
}

/// Reads `path` whole, at most `limit` bytes, for fingerprints.
pub(crate) fn read_bounded(path: &Path, limit: u64) -> Result<Vec<u8>> {
    heliodon_fs::read(path, limit).map_err(|e| failed(path, e.reason()))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A diffuse sphere on a plane under the Preetham sky and its sun, with a holdout
    /// plane (the ratio layers) and a Gaussian filter (weights that are not all 1).
    const SCENE: &str = r#"
[camera]
position = [0.0, 0.6, 3.0]
look_at = [0.0, 0.4, 0.0]
fov_deg = 40

[film]
width = 24
height = 16
spp = 4
max_depth = 3
seed = 7
filter = "gaussian"
output = "out.exr"

[[shape]]
type = "plane"
size = [20, 20]
holdout = true
material = { type = "diffuse", reflectance = [0.3, 0.3, 0.3] }

[[shape]]
type = "sphere"
translate = [0.0, 0.4, 0.0]
radius = 0.4
material = { type = "diffuse", reflectance = [0.7, 0.5, 0.3] }

[sky]
model = "preetham"
turbidity = 3

[sun]
zenith_deg = 50
azimuth_deg = 120
"#;

    /// `n` progressive passes give the batch render's pixels with `spp = n`, bit for bit
    /// (the same samples summed in the same order), so a saved interactive view is
    /// reproduced exactly by `heliodon render`.
    #[test]
    fn progressive_passes_equal_a_batch_render_of_as_many_samples() {
        let scene = Scene::from_toml_str(SCENE, ".").unwrap();
        assert!(scene.has_holdout());
        let settings = scene.settings(&RenderOptions::default()).unwrap();
        let mut film = ProgressiveFilm::new(&settings);
        // Up to 9 samples: the batch render traces a pixel's camera rays eight at a time as
        // a packet, the passes one at a time.
        for n in 1..=9u32 {
            assert!(scene.render_progressive_pass(&mut film, &|| false).unwrap());
            assert_eq!(film.samples(), n);
            let batch = scene
                .render_with(
                    0,
                    &RenderSettings { spp: n, ..settings },
                    &Refinement::default(),
                    &|_| {},
                )
                .unwrap();
            let image = film.image();
            let differing = image
                .data()
                .iter()
                .zip(batch.radiance.data())
                .filter(|(a, b)| a.to_bits() != b.to_bits())
                .count();
            assert_eq!(differing, 0, "{n} passes");
            // Not trivially equal: a pass changes the image.
            assert!(image.data().iter().any(|&v| v > 0.0));
        }
    }

    /// A scene loaded with preview lights renders as a fully loaded one once the full
    /// lights from its builder are set (what the viewer does after its first look); the
    /// preview lights themselves light it differently.
    #[test]
    fn preview_lights_give_way_to_the_full_lights() {
        let full = Scene::from_toml_str(SCENE, ".").unwrap();
        let mut quick = Scene::from_toml_str_with(SCENE, ".", LightDetail::Preview).unwrap();
        let settings = RenderSettings {
            spp: 2,
            ..full.settings(&RenderOptions::default()).unwrap()
        };
        let want = full.render_pass(&settings).unwrap();
        assert_ne!(quick.render_pass(&settings).unwrap().data(), want.data());
        let lights = quick.lights_builder(LightDetail::Full)().unwrap();
        quick.set_lights(lights).unwrap();
        assert_eq!(quick.render_pass(&settings).unwrap().data(), want.data());
    }

    /// Settings of a 2-spp render of `scene`.
    fn two_spp(scene: &Scene) -> RenderSettings {
        RenderSettings {
            spp: 2,
            ..scene.settings(&RenderOptions::default()).unwrap()
        }
    }

    /// Each frame of a day renders under its own sun whichever frame came before: the
    /// lights held from the last frame (or from loading) are reused only for the same
    /// time, and preview lights are never taken for full ones.
    #[test]
    fn a_frame_renders_under_its_own_lights_whatever_came_before() {
        let day = SCENE.replace(
            "[sun]\nzenith_deg = 50\nazimuth_deg = 120\n",
            "[sun]\nlatitude_deg = 55.8\nlongitude_deg = 12.5\ntime = \"2026-03-20T12:00:00+01:00\"\n\n[animation]\nstart = \"2026-03-20T09:00:00+01:00\"\nend = \"2026-03-20T15:00:00+01:00\"\nframes = 3\n",
        );
        let render = |scene: &Scene, index: usize| {
            let frame = scene
                .render_with(index, &two_spp(scene), &Refinement::default(), &|_| {})
                .unwrap();
            (frame.radiance.data().to_vec(), frame.sun_direction)
        };
        let fresh = |index: usize| render(&Scene::from_toml_str(&day, ".").unwrap(), index);
        let (first, last) = (fresh(0), fresh(2));
        assert_ne!(first.0, last.0);
        assert_ne!(first.1, last.1);
        let scene = Scene::from_toml_str(&day, ".").unwrap();
        assert_eq!(render(&scene, 2), last);
        assert_eq!(render(&scene, 0), first);
        assert_eq!(render(&scene, 0), first);
        let preview = Scene::from_toml_str_with(&day, ".", LightDetail::Preview).unwrap();
        assert_eq!(render(&preview, 0), first);
    }

    /// A scene lit by an environment map reads and tabulates the map once, when it is
    /// loaded: its frames render the same after the file is gone.
    #[test]
    fn an_environment_map_is_read_once_for_every_frame() {
        let dir = tempfile::tempdir().unwrap();
        let mut map = RgbImage::new(16, 8);
        for (i, px) in map.data_mut().chunks_exact_mut(3).enumerate() {
            px.copy_from_slice(&[
                0.5 + (i % 16) as f32 / 16.0,
                1.0,
                1.5 - (i / 16) as f32 / 8.0,
            ]);
        }
        let path = dir.path().join("map.exr");
        heliodon_image::codec::write(&path, &map, &Default::default()).unwrap();
        let text = SCENE.replace(
            "[sky]\nmodel = \"preetham\"\nturbidity = 3\n",
            "[sky]\nmodel = \"none\"\n\n[environment]\nfile = \"map.exr\"\nprojection = \"latlong\"\n",
        )
        .replace("[sun]\nzenith_deg = 50\nazimuth_deg = 120\n", "[sun]\nenabled = false\n");
        let scene = Scene::from_toml_str(&text, dir.path()).unwrap();
        let settings = two_spp(&scene);
        let frame = |scene: &Scene| {
            scene
                .render_with(0, &settings, &Refinement::default(), &|_| {})
                .unwrap()
                .radiance
        };
        let before = frame(&scene);
        assert!(before.data().iter().any(|&v| v > 0.0));
        std::fs::remove_file(&path).unwrap();
        assert_eq!(frame(&scene).data(), before.data());
        // A scene loaded now cannot find the map: it was not read from some cache.
        assert!(Scene::from_toml_str(&text, dir.path()).is_err());
    }

    /// A pass told to stop renders no more rows and leaves an empty film behind.
    #[test]
    fn a_stopped_pass_clears_the_film() {
        let scene = Scene::from_toml_str(SCENE, ".").unwrap();
        let settings = scene.settings(&RenderOptions::default()).unwrap();
        let mut film = ProgressiveFilm::new(&settings);
        assert!(scene.render_progressive_pass(&mut film, &|| false).unwrap());
        let rows = std::sync::atomic::AtomicU32::new(0);
        let stop = || rows.fetch_add(1, std::sync::atomic::Ordering::SeqCst) >= 3;
        assert!(!scene.render_progressive_pass(&mut film, &stop).unwrap());
        assert_eq!(film.samples(), 0);
        assert!(film.image().data().iter().all(|&v| v == 0.0));
        // It was asked again for only a few rows past the stop, not for every row.
        assert!(rows.load(std::sync::atomic::Ordering::SeqCst) <= 8);
    }
}
