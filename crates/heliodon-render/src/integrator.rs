//! The path tracer: unidirectional path tracing with next-event estimation towards the sun
//! disk and the environment, multiple importance sampling (Veach & Guibas 1995, power
//! heuristic) between light and BSDF sampling, a control variate for the environment's light
//! at level diffuse surfaces (`RenderScene::control_variate`; its coefficient from the
//! pixel's probe where the camera sees them, from a spatial cache further along a path,
//! `crate::visibility_cache`), splitting at the first hit (`RenderSettings::splits`,
//! `RenderSettings::light_samples`), Russian roulette, and holdout (shadow-catcher) surfaces that insert synthetic objects into a
//! photographed environment.
//!
//! Radiance is W·m⁻²·sr⁻¹ in linear Rec.709 along every ray. Each (pixel, sample) draws from
//! its own random stream ([`crate::rng::Rng::for_pixel_sample`]: scrambled Sobol' points,
//! stratified over the pixel's samples, in named dimensions, one per use and bounce,
//! [`crate::rng::Dimension`]; deep bounces PCG), drawn through a `PathSampler`, so an
//! image depends on the seed and nothing else: not on the number of threads, not on
//! scheduling, and a use's numbers not on what was drawn before it.
//!
//! # Holdouts
//! A camera ray that hits a holdout surface shows the photographed background `B` behind it,
//! changed by what the synthetic objects do to the surface:
//! * [`HoldoutMode::Differential`] (default; Debevec 1998, "Rendering Synthetic Objects into
//!   Real Scenes", §4–5 differential rendering): `B + (L_with − L_without)`, the difference
//!   between the holdout surface's radiance rendered with and without the synthetic objects.
//!   Light samples blocked by a synthetic object subtract their contribution (shadows); BSDF
//!   rays that hit one add the object's radiance and subtract the light it hides (shadows and
//!   interreflections). The scene's own lights (lamps, emissive shapes) are synthetic too:
//!   what they shed on the surface is in `L_with` only. The local surface's diffuse albedo is taken from the photograph, as
//!   Debevec fits the local scene's reflectance to it: the albedo for which the rendering
//!   without objects reproduces `B`. Then `B + (L_with − L_without) = B · L_with / L_without`,
//!   which is what is computed (both sums over the pixel's samples, so the ratio is stable);
//!   the material's own reflectance only matters for the light the holdout bounces onto the
//!   synthetic objects. With no synthetic object in view of the surface the ratio is exactly
//!   1, so the surface reproduces the environment exactly.
//! * [`HoldoutMode::Lecture`]: the lecture's `L_N = L_env(ω) (1/N) Σⱼ V(ωⱼ)`, the background
//!   scaled by the fraction of N light samples not blocked by synthetic objects, plus what
//!   the scene's lamps shed on the surface through the holdout material's reflectance.

use glam::Vec3A;
use heliodon_envmap::sampling::EnvironmentDraw;

use crate::bsdf::{BsdfSample, Material};
use crate::camera::Camera;
use crate::filter::Filter;
use crate::geometry::terminator::offset_ray_origin;
use crate::geometry::{Hit, Ray};
use crate::lights::local::LocalLights;
use crate::lights::{EnvironmentLight, LightSample, SunDisk};
use crate::rng::{Dimension, Rng, SampleUse};
use crate::sampling::{power_heuristic, Frame};
use crate::visibility_cache::{VisibilityCache, PROBES as CACHE_PROBES};
use crate::SceneGeometry;

/// Shadow rays of a pixel's visibility probe ([`RenderScene::probe_visibility`]).
const VISIBILITY_PROBES: u32 = 4;
/// Mixed into the seed of the visibility probes' stream, which no sample uses.
const PROBE_SEED: u64 = 0x7669_7369_6269_6c65;
/// Mixed into the seed of the visibility cache's probes ([`VisibilityCache`]).
const CACHE_SEED: u64 = 0x6365_6c6c_7669_7369;

/// The environment light's draw of `bits` ([`EnvironmentLight::start_sample`]), with what
/// it reads next prefetched where the CPU allows (the instruction comes with the geometry's
/// [`crate::Isa`]): on a map larger than the cache, its column search and the radiance
/// lookup at the point drawn each wait for memory otherwise.
#[inline]
fn start_environment_draw(
    geometry: &SceneGeometry,
    env: &EnvironmentLight,
    bits: [u32; 2],
    upper: bool,
) -> EnvironmentDraw {
    #[cfg(target_arch = "x86_64")]
    if let crate::Isa::Avx2(v3) = geometry.isa() {
        use core::arch::x86_64::_MM_HINT_T0;
        let mut prefetch = |p: *const u8| v3.sse._mm_prefetch::<_MM_HINT_T0>(p.cast());
        return env.start_sample_prefetching(bits, upper, &mut prefetch);
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = geometry;
    env.start_sample(bits, upper)
}

/// How holdout surfaces are shaded (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum HoldoutMode {
    /// Differential rendering (Debevec 1998).
    #[default]
    Differential,
    /// The lecture's visibility average.
    Lecture,
}

/// How environment light reaches diffuse and glossy surfaces.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum EnvironmentEstimator {
    /// Importance-sampled next-event estimation with MIS (default).
    #[default]
    ImportanceSampled,
    /// The lecture's estimator `ρ/π Σⱼ V(ωⱼ) L_env(ωⱼ) cos θⱼ Δωⱼ` over N directions in equal
    /// solid-angle strata of the hemisphere (Δω = 2π/N), for comparison: unbiased but noisy
    /// under a small bright sun, which is the point of showing it.
    Lecture {
        /// Directions per shading point.
        directions: u32,
    },
}

/// Everything the integrator needs.
pub struct RenderScene {
    /// Shapes and their acceleration structure.
    pub geometry: SceneGeometry,
    /// Material of each shape (indexed by shape id).
    pub materials: Vec<Material>,
    /// Whether each shape is a holdout.
    pub holdout: Vec<bool>,
    /// The camera.
    pub camera: Camera,
    /// Environment lighting (sky or photographed panorama, the sun split off).
    pub environment: Option<EnvironmentLight>,
    /// What camera rays and holdouts show behind them, when it differs from the lighting
    /// environment (the photograph with its sun); `None`: the lighting environment and sun.
    pub background: Option<EnvironmentLight>,
    /// The sun.
    pub sun: Option<SunDisk>,
    /// Lamps and emissive shapes (`LocalLights::default()` for none).
    pub lights: LocalLights,
}

/// Sampling settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    /// Image width, px.
    pub width: u32,
    /// Image height, px.
    pub height: u32,
    /// Samples per pixel.
    pub spp: u32,
    /// Maximum number of bounces (1 = direct light only).
    pub max_depth: u32,
    /// Seed of every random stream.
    pub seed: u64,
    /// Multiple importance sampling; off: light sampling only for lights (BSDF-sampled rays
    /// see lights only after specular bounces), the same expectation with more noise.
    pub mis: bool,
    /// Holdout shading.
    pub holdout: HoldoutMode,
    /// Environment estimator.
    pub environment_estimator: EnvironmentEstimator,
    /// Start shadow rays from Hanika's displaced shading point (Hanika 2021) rather than the
    /// hit point; off only to show the shadow-terminator artefact it removes.
    pub terminator_fix: bool,
    /// Russian roulette (survival probability `min(max β, 0.95)`) once a path has this many
    /// bounces (Mitsuba 3's `rr_depth`, which counts segments, is this + 1); above
    /// `max_depth` it never starts.
    pub rr_depth: u32,
    /// The pixel reconstruction filter ([`crate::filter`]).
    pub filter: Filter,
    /// Paths each camera sample continues from the surface its camera ray hits (≥ 1;
    /// splitting, Arvo & Kirk 1990, "Particle Transport and Image Synthesis", SIGGRAPH,
    /// §4.2): the camera ray, its hit and its light samples are shared, each branch draws
    /// its own BSDF sample and everything after it, and their mean is the sample's
    /// indirect light. Where the indirect light is most of the noise but little of the
    /// cost (open scenes under a sun), a few branches lower the error for the time.
    pub splits: u32,
    /// Light samples at the surface a camera ray hits (≥ 1): each light (sun, environment,
    /// one lamp by the light sampler) is sampled this many times there, on Sobol' indices of
    /// their own ([`crate::rng::Rng::branch`]), each counting 1/n, with the MIS weights
    /// counting them all (Veach 1997, eq. 9.13). Only with the importance-sampled
    /// environment estimator (the lecture's has its own direction count).
    pub light_samples: u32,
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            width: 256,
            height: 256,
            spp: 16,
            max_depth: 5,
            seed: 0,
            mis: true,
            holdout: HoldoutMode::default(),
            environment_estimator: EnvironmentEstimator::default(),
            terminator_fix: true,
            rr_depth: 4,
            filter: Filter::default(),
            splits: 1,
            light_samples: 1,
        }
    }
}

/// How many light and BSDF samples a vertex takes ([`RenderSettings::light_samples`],
/// [`RenderSettings::splits`] at the camera ray's hit, one each elsewhere): each strategy's
/// density enters the MIS weights times its count (Veach 1997, eq. 9.13), so that the weights
/// of the vertex's samples still sum to 1 wherever both strategies reach.
#[derive(Clone, Copy)]
struct SampleCounts {
    light: f32,
    bsdf: f32,
}

impl SampleCounts {
    const ONE: Self = Self {
        light: 1.0,
        bsdf: 1.0,
    };

    /// The power-heuristic weight of a light sample of density `light_pdf` against the BSDF
    /// samples of density `bsdf_pdf` (both sr⁻¹).
    #[inline]
    fn light_weight(self, light_pdf: f32, bsdf_pdf: f32) -> f32 {
        power_heuristic(self.light * light_pdf, self.bsdf * bsdf_pdf)
    }
}

/// Where a BSDF sample leads ([`RenderScene::continuation`]).
struct Continuation {
    /// Radiance to add (times the throughput so far): the control variate's share along a
    /// sample that ends below the facet.
    control: Vec3A,
    /// The next segment: throughput factor, MIS state and ray; `None` where the path ends.
    next: Option<(Vec3A, Previous, Ray)>,
}

/// State of the previous path vertex, for MIS when a ray reaches a light.
#[derive(Clone, Copy)]
struct Previous {
    /// The BSDF sample's density, sr⁻¹, times the number of BSDF samples its vertex took
    /// ([`RenderSettings::splits`]): `n p`, the BSDF strategy's share in the MIS weights
    /// (Veach 1997, eq. 9.13, for unequal sample counts).
    pdf: f32,
    /// Light samples the vertex took of each light ([`RenderSettings::light_samples`]): a
    /// light's density enters the MIS weights of the BSDF sample times this.
    light_samples: f32,
    delta: bool,
    /// Whether the vertex drew its environment sample from the upper-hemisphere table
    /// ([`EnvironmentLight::start_sample`]), so that escaped rays weigh against that one.
    upper_env: bool,
    /// The share `c` of the environment that the vertex's control variate takes off the
    /// light along its BSDF sample ([`RenderScene::control_variate`]; 0 without one): an
    /// escaped ray adds `1 − c` of its MIS-weighted environment light, a ray that hits
    /// something subtracts `c` of it.
    env_control: f32,
    /// Where the local lights were sampled from at the vertex (its shadow-ray origin), m,
    /// for the MIS weight of a ray that hits an emissive shape.
    point: Vec3A,
}

/// Where a path starts: its ray, the ray's nearest hit when the caller has already traced it
/// (`None`: trace it here), the bounce it starts at, the vertex before it, and whether the
/// ray comes from the camera.
struct PathStart {
    ray: Ray,
    first: Option<Hit>,
    depth: u32,
    prev: Previous,
    camera: bool,
}

/// Light samples drawn at a vertex ([`RenderScene::draw_direct`]).
struct DrawnLights {
    sun: Option<LightSample>,
    environment: Option<LightSample>,
    /// A local light chosen by power.
    local: Option<LightSample>,
    /// The lecture estimator's environment sum, already traced.
    lecture: Option<Vec3A>,
    /// The control variate's `α` at the vertex (0: none; [`RenderScene::control_variate`]).
    env_alpha: f32,
}

/// A surface interaction prepared for shading.
struct Shading {
    material: Material,
    frame: Frame,
    /// Geometric normal, on the side of the incoming ray for opaque materials.
    ng: Vec3A,
    wo_local: Vec3A,
    /// Origin for shadow rays (terminator-fixed, offset).
    shadow_origin: Vec3A,
    /// Whether `shadow_origin` was displaced off a curved (smooth-normal) surface.
    displaced: bool,
    point: Vec3A,
    /// Rounding-error bound of `point`, m ([`Hit::point_error`]).
    point_error: f32,
}

impl RenderScene {
    fn shade(&self, hit: &Hit, ray_dir: Vec3A, settings: &RenderSettings) -> Shading {
        let material = self.materials[hit.shape as usize];
        let wo = -ray_dir;
        let mut ng = hit.geometric_normal;
        let mut ns = hit.shading_normal;
        if ns.dot(ng) < 0.0 {
            ns = -ns;
        }
        if !material.transmits() {
            if ng.dot(wo) < 0.0 {
                ng = -ng;
                ns = -ns;
            }
            ns = bend_towards_viewer(ns, ng, wo);
        }
        let frame = Frame::new(ns);
        let side = if ng.dot(wo) >= 0.0 { ng } else { -ng };
        let lifted = if settings.terminator_fix {
            self.geometry.shadow_ray_origin(hit)
        } else {
            hit.point
        };
        // Hanika's displacement only ever moves the point out of the surface on the shading
        // side; use it when it lies on the side the light is on.
        let displaced = lifted != hit.point && (lifted - hit.point).dot(side) > 0.0;
        let base = if displaced { lifted } else { hit.point };
        Shading {
            material,
            frame,
            ng,
            wo_local: frame.to_local(wo),
            shadow_origin: offset_ray_origin(base, side, hit.point_error),
            displaced,
            point: hit.point,
            point_error: hit.point_error,
        }
    }

    /// Emission seen along an escaped ray: environment and sun, each weighted against the
    /// previous vertex's BSDF sampling.
    fn escaped(
        &self,
        dir: Vec3A,
        prev: Previous,
        settings: &RenderSettings,
        camera: bool,
    ) -> Vec3A {
        if camera {
            if let Some(bg) = &self.background {
                return bg.eval(dir);
            }
        }
        let mut l = Vec3A::ZERO;
        if let Some(env) = &self.environment {
            if prev.delta {
                l += env.eval(dir);
            } else if settings.mis
                && !matches!(
                    settings.environment_estimator,
                    EnvironmentEstimator::Lecture { .. }
                )
            {
                // Under a control variate the vertex keeps `1 − c` of this light (none, and
                // no lookup, on a level surface whose visibility probe saw all of the sky).
                let keep = 1.0 - prev.env_control;
                if keep != 0.0 {
                    let (le, pdf) = env.eval_pdf(dir, prev.upper_env);
                    l += le * (power_heuristic(prev.pdf, prev.light_samples * pdf) * keep);
                }
            }
            // Otherwise the light samples alone count the environment (weight 0 here).
        }
        if let Some(sun) = &self.sun {
            let le = sun.eval(dir);
            if le != Vec3A::ZERO {
                let w = if prev.delta {
                    1.0
                } else if !settings.mis {
                    0.0
                } else {
                    power_heuristic(prev.pdf, prev.light_samples * sun.pdf(dir))
                };
                l += le * w;
            }
        }
        l
    }

    /// Direct light at a non-delta vertex, sun and environment samples with MIS, part one:
    /// the light samples, drawn (and the environment's tables and texels read) before the
    /// caller samples the BSDF, which does not depend on them, so that those memory reads
    /// complete meanwhile; the lecture estimator, which traces as it draws, is evaluated
    /// here whole. The light samples' shadow rays wait for [`Self::finish_direct`]. With
    /// `upper` the environment sample comes from the table over the upper hemisphere
    /// ([`Self::faces_up`]).
    fn draw_direct(
        &self,
        s: &Shading,
        sampler: &mut PathSampler,
        settings: &RenderSettings,
        upper: bool,
        env_alpha: f32,
    ) -> DrawnLights {
        let mut drawn = DrawnLights {
            sun: self
                .sun
                .as_ref()
                .map(|sun| sun.sample(sampler.get_2d(SampleUse::Sun))),
            environment: None,
            local: self.sample_local_light(s.shadow_origin, sampler),
            lecture: None,
            env_alpha,
        };
        if let Some(env) = &self.environment {
            match settings.environment_estimator {
                EnvironmentEstimator::ImportanceSampled => {
                    // An opaque surface receives nothing from below its geometric normal
                    // (`light_sample_contribution`): skip those samples' radiance lookup.
                    // Under the control variate a sample below a tilted facet still
                    // carries the level surface's term (`controlled_light_sample`).
                    let above = (!s.material.transmits() && env_alpha == 0.0).then_some(s.ng);
                    let bits = sampler.get_2d_bits(SampleUse::Environment);
                    let draw = start_environment_draw(&self.geometry, env, bits, upper);
                    drawn.environment = env.finish_sample(draw, above);
                }
                EnvironmentEstimator::Lecture { directions } => {
                    drawn.lecture =
                        Some(self.lecture_environment(s, env, directions.max(1), &mut sampler.rng));
                }
            }
        }
        drawn
    }

    /// A local light chosen by the light sampler and a point on it, seen from `p`.
    fn sample_local_light(&self, p: Vec3A, sampler: &mut PathSampler) -> Option<LightSample> {
        if self.lights.is_empty() {
            return None;
        }
        let u_light = sampler.get_1d(SampleUse::LightChoice);
        let u_triangle = sampler.get_1d(SampleUse::LocalLightTriangle);
        let [a, b] = sampler.get_2d(SampleUse::LocalLight);
        self.lights.sample_li(p, u_light, [u_triangle, a, b])
    }

    /// Whether the environment sample at `s` comes from the table over the upper hemisphere
    /// (`d_y > 0`): an opaque surface facing up (geometric normal within 8° of `+y`)
    /// without Hanika's displacement, which therefore receives light only from above its
    /// facet ([`Self::light_sample_contribution`]). This changes the light-sampling
    /// distribution at the vertex, not the estimate: directions above the facet with
    /// `d_y ≤ 0` (a tilted facet) have light-sampling density 0 there, and the BSDF
    /// samples, which reach every direction above the facet, count them with MIS weight 1
    /// (Veach 1997, *Robust Monte Carlo Methods for Light Transport Simulation*, §9.2.1:
    /// the weights need only sum to 1 over the strategies whose density is positive).
    /// Without MIS the BSDF samples do not count the environment at all, so those
    /// directions would be lost: the upper table is used with MIS only.
    fn faces_up(&self, s: &Shading, settings: &RenderSettings) -> bool {
        settings.mis
            && !s.material.transmits()
            && !s.displaced
            && s.ng.y >= 0.99
            && self
                .environment
                .as_ref()
                .is_some_and(EnvironmentLight::has_upper_table)
    }

    /// The control variate's `α` for the environment light at `s` with the pixel's probed
    /// `visibility` (0: none). At a diffuse surface facing up, the environment's light
    /// samples come from the upper table, whose density is `∝ L max(d_y, 0)`, nearly the
    /// integrand `f cos L V`; what noise remains there is the colour of `L` against its
    /// luminance and the visibility `V`. A control variate (Veach 1997, *Robust Monte Carlo
    /// Methods for Light Transport Simulation*, §2.5.3; for visibility, Clarberg &
    /// Akenine-Möller 2008, "Exploiting Visibility Correlation in Direct Illumination", CGF
    /// 27(4)) adds `α ∫ g L`, the light an unoccluded level surface receives (`g = ρ/π
    /// max(d_y, 0)`, integral [`EnvironmentLight::upward_irradiance`]), and estimates only
    /// `∫ (f cos V − α g) L` with both strategies and MIS, so where the sky is unblocked the
    /// estimate is exact. It is unbiased for any `α` chosen independently of the vertex's
    /// light and BSDF samples; the variance of the blocked part is least for `α` near the
    /// visibility, so `α` is the pixel's probed visibility ([`RenderScene::probe_visibility`]),
    /// which keeps the noise of an interior (a floor under a roof: `α ≈ 0`) as it was. Only
    /// at the camera ray's hit, where the probe looked.
    fn control_variate(
        &self,
        s: &Shading,
        settings: &RenderSettings,
        upper: bool,
        visibility: f32,
    ) -> f32 {
        if visibility > 0.0 && self.controllable(s, settings, upper) {
            visibility
        } else {
            0.0
        }
    }

    /// Whether the control variate applies at `s`: a diffuse surface facing up
    /// ([`Self::faces_up`]), seen from above, importance-sampled environment light whose
    /// upward irradiance is known.
    fn controllable(&self, s: &Shading, settings: &RenderSettings, upper: bool) -> bool {
        upper
            && matches!(s.material, Material::Diffuse(_))
            && s.wo_local.z > 0.0
            && matches!(
                settings.environment_estimator,
                EnvironmentEstimator::ImportanceSampled
            )
            && self
                .environment
                .as_ref()
                .is_some_and(|e| e.upward_irradiance().is_some())
    }

    /// `∫ g L dω = ρ/π E_up`: the environment light an unoccluded level diffuse surface
    /// reflects at `s`, W·m⁻²·sr⁻¹ (zero where the control variate does not apply).
    fn upward_light(&self, s: &Shading) -> Vec3A {
        match (
            s.material,
            self.environment
                .as_ref()
                .and_then(EnvironmentLight::upward_irradiance),
        ) {
            (Material::Diffuse(d), Some(e)) => d.reflectance * std::f32::consts::FRAC_1_PI * e,
            _ => Vec3A::ZERO,
        }
    }

    /// The fraction of the environment's light that reaches the first surface the camera ray
    /// `ray` hits (the pixel centre's), from [`VISIBILITY_PROBES`] shadow rays along samples
    /// of the upper table drawn from a stream of their own (`seed`, `pixel`), so that it
    /// does not depend on any sample of the pixel: the control variate's `α`
    /// ([`Self::control_variate`]). 0 where the control variate does not apply.
    pub(crate) fn probe_visibility(&self, ray: &Ray, settings: &RenderSettings, pixel: u64) -> f32 {
        let Some(env) = &self.environment else {
            return 0.0;
        };
        let Some(hit) = self.geometry.intersect(ray) else {
            return 0.0;
        };
        if self.holdout[hit.shape as usize] {
            return 0.0;
        }
        let s = self.shade(&hit, ray.dir, settings);
        if !self.controllable(&s, settings, self.faces_up(&s, settings)) {
            return 0.0;
        }
        let mut rng = Rng::for_sample(settings.seed ^ PROBE_SEED, pixel, u64::MAX);
        Self::visible_fraction(
            env,
            &self.geometry,
            s.shadow_origin,
            s.ng,
            &mut rng,
            VISIBILITY_PROBES,
        )
    }

    /// The fraction of `probes` upper-table samples of the environment above the plane of
    /// `normal` whose shadow rays from `origin` reach the sky (0 if none is above it).
    fn visible_fraction(
        env: &EnvironmentLight,
        geometry: &SceneGeometry,
        origin: Vec3A,
        normal: Vec3A,
        rng: &mut Rng,
        probes: u32,
    ) -> f32 {
        let (mut seen, mut drawn) = (0u32, 0u32);
        for _ in 0..probes {
            let draw = start_environment_draw(geometry, env, rng.next_2d_bits(), true);
            let Some(ls) = env.finish_sample(draw, Some(normal)) else {
                continue;
            };
            drawn += 1;
            if !geometry.occluded(&shadow_ray(origin, &ls)) {
                seen += 1;
            }
        }
        if drawn == 0 {
            0.0
        } else {
            seen as f32 / drawn as f32
        }
    }

    /// The cache of visibilities for the control variate past the camera's hit, for a
    /// render with `settings` (`None` where the control variate cannot apply: no
    /// importance-sampled environment with a known upward irradiance, or no MIS).
    pub(crate) fn visibility_cache(&self, settings: &RenderSettings) -> Option<VisibilityCache> {
        let env = self.environment.as_ref()?;
        if !settings.mis
            || !env.has_upper_table()
            || env.upward_irradiance().is_none()
            || !matches!(
                settings.environment_estimator,
                EnvironmentEstimator::ImportanceSampled
            )
        {
            return None;
        }
        let w = settings.width.max(1) as f32;
        let (a, b) = (
            self.camera.direction(0.5, 0.5).normalize(),
            self.camera.direction(0.5 + 1.0 / w, 0.5).normalize(),
        );
        Some(VisibilityCache::new(
            self.camera.origin(),
            a.dot(b).clamp(-1.0, 1.0).acos(),
        ))
    }

    /// The control variate's `α` at a level vertex past the camera's hit: the cached
    /// visibility of its cell ([`VisibilityCache`]), measured from the cell's own stream.
    fn cached_visibility(
        &self,
        cache: &VisibilityCache,
        p: Vec3A,
        settings: &RenderSettings,
    ) -> f32 {
        let (Some(env), Some(cell)) = (&self.environment, cache.cell(p)) else {
            return 0.0;
        };
        cache.visibility(cell, |cell| {
            let mut rng = Rng::for_sample(settings.seed ^ CACHE_SEED, cell.key, u64::MAX);
            Self::visible_fraction(
                env,
                &self.geometry,
                cell.origin,
                Vec3A::Y,
                &mut rng,
                CACHE_PROBES,
            )
        })
    }

    /// The light samples' contributions (shadow rays, BSDF, MIS): sun, then environment.
    /// `counts` are the vertex's samples, for the MIS weights.
    fn finish_direct(
        &self,
        s: &Shading,
        drawn: &DrawnLights,
        settings: &RenderSettings,
        counts: SampleCounts,
    ) -> Vec3A {
        let mut l = Vec3A::ZERO;
        if let Some(ls) = &drawn.sun {
            l += self.light_sample_contribution(s, ls, settings, counts);
        }
        if let Some(ls) = &drawn.environment {
            l += if drawn.env_alpha > 0.0 {
                self.controlled_light_sample(s, ls, drawn.env_alpha, counts)
            } else {
                self.light_sample_contribution(s, ls, settings, counts)
            };
        }
        if let Some(ls) = &drawn.local {
            l += self.light_sample_contribution(s, ls, settings, counts);
        }
        if let Some(lecture) = drawn.lecture {
            l += lecture;
        }
        l
    }

    /// The environment light sample's term under the control variate with `alpha`
    /// ([`RenderScene::control_variate`]): `(f cos V − α g) L w / p`, MIS-weighted, where `g =
    /// ρ/π max(d_y, 0)` is the unoccluded upward surface whose integral the vertex added.
    fn controlled_light_sample(
        &self,
        s: &Shading,
        ls: &LightSample,
        alpha: f32,
        counts: SampleCounts,
    ) -> Vec3A {
        let (wi, radiance, pdf) = (ls.wi, ls.radiance, ls.pdf);
        let Material::Diffuse(diffuse) = s.material else {
            return Vec3A::ZERO;
        };
        if pdf <= 0.0 || radiance == Vec3A::ZERO {
            return Vec3A::ZERO;
        }
        let wi_local = s.frame.to_local(wi);
        let g = diffuse.reflectance * (std::f32::consts::FRAC_1_PI * wi.y.max(0.0));
        // `f cos V`, zero below the facet (no displacement at these vertices: `faces_up`).
        let f = if wi.dot(s.ng) > 0.0 {
            s.material.eval(s.wo_local, wi_local)
        } else {
            Vec3A::ZERO
        };
        let seen = f != Vec3A::ZERO && !self.geometry.occluded(&shadow_ray(s.shadow_origin, ls));
        let term = if seen { f - alpha * g } else { -alpha * g };
        if term == Vec3A::ZERO {
            return Vec3A::ZERO;
        }
        let w = counts.light_weight(ls.mis_pdf, s.material.pdf(s.wo_local, wi_local));
        term * radiance * (w / pdf)
    }

    /// `f cos L / pdf` for one light sample, MIS-weighted (with its `mis_pdf`, the vertex
    /// taking `counts` samples), zero when occluded.
    fn light_sample_contribution(
        &self,
        s: &Shading,
        ls: &LightSample,
        settings: &RenderSettings,
        counts: SampleCounts,
    ) -> Vec3A {
        let (wi, radiance, pdf) = (ls.wi, ls.radiance, ls.pdf);
        // Below the geometric surface a light is only reachable with the terminator fix: from
        // Hanika's displaced point, a shadow ray towards a light that the smooth shading normal
        // faces but the flat facet does not clears the facet (Hanika 2021, §3), which removes
        // the faceted dark terminator; without the fix such light is rejected.
        let below_facet = !s.material.transmits() && wi.dot(s.ng) <= 0.0;
        if pdf <= 0.0
            || radiance == Vec3A::ZERO
            || (below_facet && !(s.displaced && settings.terminator_fix))
        {
            return Vec3A::ZERO;
        }
        let wi_local = s.frame.to_local(wi);
        let f = s.material.eval(s.wo_local, wi_local);
        if f == Vec3A::ZERO {
            return Vec3A::ZERO;
        }
        if self.geometry.occluded(&shadow_ray(s.shadow_origin, ls)) {
            return Vec3A::ZERO;
        }
        let w = if settings.mis {
            counts.light_weight(ls.mis_pdf, s.material.pdf(s.wo_local, wi_local))
        } else {
            1.0
        };
        f * radiance * (w / pdf)
    }

    /// The lecture's deterministic-stratified environment sum at one shading point.
    fn lecture_environment(
        &self,
        s: &Shading,
        env: &EnvironmentLight,
        n: u32,
        rng: &mut Rng,
    ) -> Vec3A {
        // Equal-area strata of the hemisphere around the shading normal: cos θ uniform in
        // [0, 1] and φ uniform, one jittered direction per stratum (√N × √N grid).
        let side = (n as f32).sqrt().ceil() as u32;
        let count = side * side;
        let d_omega = std::f32::consts::TAU / count as f32;
        let mut sum = Vec3A::ZERO;
        for i in 0..side {
            for j in 0..side {
                let [a, b] = rng.next_2d();
                let cos_t = (i as f32 + a) / side as f32;
                let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
                let phi = std::f32::consts::TAU * (j as f32 + b) / side as f32;
                let local = Vec3A::new(sin_t * phi.cos(), sin_t * phi.sin(), cos_t);
                let wi = s.frame.to_world(local);
                if wi.dot(s.ng) <= 0.0 {
                    continue;
                }
                let f = s.material.eval(s.wo_local, local);
                if f == Vec3A::ZERO || self.geometry.occluded(&Ray::infinite(s.shadow_origin, wi)) {
                    continue;
                }
                sum += f * env.eval(wi) * d_omega;
            }
        }
        sum
    }

    /// Radiance along a path by path tracing, from `start` on.
    fn radiance(
        &self,
        start: PathStart,
        sampler: &mut PathSampler,
        settings: &RenderSettings,
    ) -> Vec3A {
        let PathStart {
            mut ray,
            mut first,
            mut depth,
            mut prev,
            camera,
        } = start;
        let mut l = Vec3A::ZERO;
        let mut beta = Vec3A::ONE;
        let mut is_camera = camera;
        loop {
            let Some(hit) = first.take().or_else(|| self.geometry.intersect(&ray)) else {
                l += beta * self.escaped(ray.dir, prev, settings, is_camera);
                break;
            };
            is_camera = false;
            if prev.env_control != 0.0 {
                // The control variate's share of the light this BSDF sample's direction would
                // have brought unoccluded (`escaped` keeps the rest when it escapes).
                if let Some(env) = &self.environment {
                    let (le, pdf) = env.eval_pdf(ray.dir, prev.upper_env);
                    l -= beta
                        * le
                        * (power_heuristic(prev.pdf, prev.light_samples * pdf) * prev.env_control);
                }
            }
            if let Some((i, light)) = self.lights.emitter(hit.shape) {
                let le = light.emitted(hit.geometric_normal, -ray.dir);
                if le != Vec3A::ZERO {
                    let w = if prev.delta {
                        1.0
                    } else if !settings.mis {
                        0.0
                    } else {
                        let pdf =
                            self.lights
                                .pdf_li_area(i, prev.point, hit.point, hit.geometric_normal);
                        power_heuristic(prev.pdf, prev.light_samples * pdf)
                    };
                    l += beta * le * w;
                }
            }
            if depth >= settings.max_depth {
                break;
            }
            // Light samples first (their table and texel reads go out), the BSDF sample,
            // which does not depend on them, in between, then the light samples' shadow
            // rays, which do (each draw from its own named dimension).
            let s = self.shade(&hit, ray.dir, settings);
            let upper = self.faces_up(&s, settings);
            let first_hit = camera && depth == 0;
            let env_alpha = if first_hit {
                self.control_variate(&s, settings, upper, sampler.visibility)
            } else if let Some(cache) = sampler
                .cache
                .filter(|_| self.controllable(&s, settings, upper))
            {
                self.cached_visibility(cache, s.point, settings)
            } else {
                0.0
            };
            sampler.bounce = depth;
            let counts = SampleCounts {
                light: if first_hit && self.samples_lights_at_first_hit(settings) {
                    settings.light_samples as f32
                } else {
                    1.0
                },
                bsdf: if first_hit {
                    settings.splits.max(1) as f32
                } else {
                    1.0
                },
            };
            let delta = s.material.is_delta();
            let drawn = (!delta && counts.light == 1.0)
                .then(|| self.draw_direct(&s, sampler, settings, upper, env_alpha));
            if env_alpha > 0.0 {
                l += beta * env_alpha * self.upward_light(&s);
            }
            if !delta && counts.light > 1.0 {
                // Several light samples, each on a stream of its own, each counting 1/n.
                let n = counts.light as u32;
                let share = beta / counts.light;
                for j in 0..n {
                    let mut branch = sampler.branch(j, n);
                    let drawn = self.draw_direct(&s, &mut branch, settings, upper, env_alpha);
                    l += share * self.finish_direct(&s, &drawn, settings, counts);
                }
            }
            if counts.bsdf > 1.0 {
                // Splitting: each branch takes its own BSDF sample and path from here, on a
                // stream of its own, and counts 1/n (the vertex's light samples, drawn once,
                // weigh against all n BSDF samples).
                if let Some(drawn) = &drawn {
                    l += beta * self.finish_direct(&s, drawn, settings, counts);
                }
                let splits = counts.bsdf as u32;
                let share = beta / counts.bsdf;
                for k in 0..splits {
                    let mut branch = sampler.branch(k, splits);
                    let sampled = self.sample_bsdf(&s, &mut branch);
                    let Some(bs) = sampled else { continue };
                    let step = self.continuation(
                        &s,
                        &bs,
                        upper,
                        env_alpha,
                        counts,
                        &mut branch,
                        (beta, depth),
                        settings,
                    );
                    l += share * step.control;
                    if let Some((weight, prev, ray)) = step.next {
                        let start = PathStart {
                            ray,
                            first: None,
                            depth: depth + 1,
                            prev,
                            camera: false,
                        };
                        l += share * weight * self.radiance(start, &mut branch, settings);
                    }
                }
                break;
            }
            let sampled = self.sample_bsdf(&s, sampler);
            if let Some(drawn) = &drawn {
                l += beta * self.finish_direct(&s, drawn, settings, counts);
            }
            let Some(bs) = sampled else {
                break;
            };
            let step = self.continuation(
                &s,
                &bs,
                upper,
                env_alpha,
                counts,
                sampler,
                (beta, depth),
                settings,
            );
            l += beta * step.control;
            let Some((weight, next_prev, next_ray)) = step.next else {
                break;
            };
            beta *= weight;
            prev = next_prev;
            ray = next_ray;
            depth += 1;
        }
        l
    }

    /// Whether [`RenderSettings::light_samples`] applies: the importance-sampled environment
    /// estimator (the lecture's draws its own directions from the PCG stream, which the
    /// light samples' branches do not keep apart).
    fn samples_lights_at_first_hit(&self, settings: &RenderSettings) -> bool {
        settings.light_samples > 1
            && matches!(
                settings.environment_estimator,
                EnvironmentEstimator::ImportanceSampled
            )
    }

    /// The BSDF sample at vertex `s` from the sampler's current bounce.
    #[inline]
    fn sample_bsdf(&self, s: &Shading, sampler: &mut PathSampler) -> Option<BsdfSample> {
        let u = sampler.get_2d(SampleUse::Bsdf);
        let u_lobe = if s.material.samples_lobe() {
            sampler.get_1d(SampleUse::BsdfLobe)
        } else {
            0.0
        };
        s.material.sample(s.wo_local, u, u_lobe)
    }

    /// What the BSDF sample `bs` of vertex `s` (at bounce `depth`, which takes `counts`
    /// samples) leads to: the control variate's share of its direction when the path ends
    /// below the facet, and otherwise the throughput factor, MIS state and ray of the next
    /// segment, unless Russian roulette (from `sampler`'s current bounce, on the path's
    /// throughput `beta` up to `s` times the sample's weight) ends the path.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn continuation(
        &self,
        s: &Shading,
        bs: &BsdfSample,
        upper: bool,
        env_alpha: f32,
        counts: SampleCounts,
        sampler: &mut PathSampler,
        (beta, depth): (Vec3A, u32),
        settings: &RenderSettings,
    ) -> Continuation {
        let mut step = Continuation {
            control: Vec3A::ZERO,
            next: None,
        };
        let wi = s.frame.to_world(bs.wi);
        let reflecting = wi.dot(s.ng) > 0.0;
        let mis_pdf = counts.bsdf * bs.pdf;
        // The control variate's `g / (f cos)` along the BSDF sample: `α d_y⁺ / cos θ_n`.
        let env_control = if env_alpha > 0.0 && bs.wi.z > 0.0 {
            env_alpha * wi.y.max(0.0) / bs.wi.z
        } else {
            0.0
        };
        if !s.material.transmits() && !reflecting {
            if env_control != 0.0 {
                // The path ends below the facet; its BSDF sample still takes the control
                // variate's share off (the ray cannot continue to do it).
                if let Some(env) = &self.environment {
                    let (le, pdf) = env.eval_pdf(wi, upper);
                    step.control = -(bs.weight
                        * le
                        * (power_heuristic(mis_pdf, counts.light * pdf) * env_control));
                }
            }
            return step;
        }
        let mut weight = bs.weight;
        let prev = Previous {
            pdf: mis_pdf,
            light_samples: counts.light,
            delta: bs.delta,
            upper_env: upper,
            env_control,
            point: s.shadow_origin,
        };
        if depth + 1 >= settings.rr_depth {
            let survive = (beta * weight).max_element().min(0.95);
            if sampler.get_1d(SampleUse::Roulette) >= survive {
                return step;
            }
            weight /= survive;
        }
        let side = if wi.dot(s.ng) >= 0.0 { s.ng } else { -s.ng };
        let ray = Ray::infinite(offset_ray_origin(s.point, side, s.point_error), wi);
        step.next = Some((weight, prev, ray));
        step
    }

    /// First hit of a ray that ignores nothing, and whether a holdout surface blocks it
    /// (in front of or behind a synthetic object).
    fn blocked_by_holdout_beyond(&self, origin: Vec3A, dir: Vec3A) -> bool {
        let mut o = origin;
        for _ in 0..16 {
            let Some(h) = self.geometry.intersect(&Ray::infinite(o, dir)) else {
                return false;
            };
            if self.holdout[h.shape as usize] {
                return true;
            }
            let n = if h.geometric_normal.dot(dir) < 0.0 {
                -h.geometric_normal
            } else {
                h.geometric_normal
            };
            o = offset_ray_origin(h.point, n, h.point_error);
        }
        false
    }

    /// Radiance of the lights (environment + sun) along `dir`, with the MIS weight the BSDF
    /// strategy would give them.
    fn lights_along(&self, dir: Vec3A, bsdf_pdf: f32, settings: &RenderSettings) -> Vec3A {
        let prev = Previous {
            pdf: bsdf_pdf,
            delta: false,
            upper_env: false,
            env_control: 0.0,
            light_samples: 1.0,
            point: Vec3A::ZERO,
        };
        self.escaped(dir, prev, settings, false)
    }

    /// One sample of `L_with − L_without` and of `L_without` at a holdout point (module docs).
    fn holdout_difference(
        &self,
        s: &Shading,
        sampler: &mut PathSampler,
        settings: &RenderSettings,
    ) -> (Vec3A, Vec3A) {
        let mut delta = Vec3A::ZERO;
        let mut without = Vec3A::ZERO;
        // Light samples: all count towards `without` unless holdout geometry hides them (it
        // hides them in both renderings); those hidden by a synthetic object subtract.
        let light = |ls: &LightSample, delta: &mut Vec3A, without: &mut Vec3A| {
            let (wi, radiance, pdf) = (ls.wi, ls.radiance, ls.pdf);
            if pdf <= 0.0 || wi.dot(s.ng) <= 0.0 {
                return;
            }
            let wi_local = s.frame.to_local(wi);
            let f = s.material.eval(s.wo_local, wi_local);
            if f == Vec3A::ZERO {
                return;
            }
            let occluded = self.geometry.occluded(&Ray::infinite(s.shadow_origin, wi));
            if occluded && self.blocked_by_holdout_beyond(s.shadow_origin, wi) {
                return;
            }
            let w = if settings.mis {
                power_heuristic(ls.mis_pdf, s.material.pdf(s.wo_local, wi_local))
            } else {
                1.0
            };
            let c = f * radiance * (w / pdf);
            *without += c;
            if occluded {
                *delta -= c;
            }
        };
        if let Some(sun) = &self.sun {
            let ls = sun.sample(sampler.get_2d(SampleUse::Sun));
            light(&ls, &mut delta, &mut without);
        }
        if let Some(env) = &self.environment {
            if let Some(ls) = env.sample_u32(sampler.get_2d_bits(SampleUse::Environment)) {
                light(&ls, &mut delta, &mut without);
            }
        }
        // The scene's own lights are synthetic: what reaches the surface from them is in
        // `L_with` only (sampled as at any vertex, so that BSDF rays that hit an emitter
        // weigh against it in `radiance`).
        if let Some(ls) = self.sample_local_light(s.shadow_origin, sampler) {
            delta += self.light_sample_contribution(s, &ls, settings, SampleCounts::ONE);
        }
        // A BSDF ray sees the lights in `without`; where it hits a synthetic object, `with`
        // sees the object instead.
        let u = sampler.get_2d(SampleUse::Bsdf);
        let u_lobe = sampler.get_1d(SampleUse::BsdfLobe);
        if let Some(bs) = s.material.sample(s.wo_local, u, u_lobe) {
            let wi = s.frame.to_world(bs.wi);
            if wi.dot(s.ng) > 0.0 {
                let ray = Ray::infinite(offset_ray_origin(s.point, s.ng, s.point_error), wi);
                let hit = self.geometry.intersect(&ray);
                let hidden_by_holdout = match &hit {
                    Some(h) => {
                        self.holdout[h.shape as usize]
                            || self.blocked_by_holdout_beyond(s.shadow_origin, wi)
                    }
                    None => false,
                };
                if !hidden_by_holdout {
                    let lights = bs.weight * self.lights_along(wi, bs.pdf, settings);
                    without += lights;
                    if hit.is_some() {
                        let prev = Previous {
                            pdf: bs.pdf,
                            delta: bs.delta,
                            upper_env: false,
                            env_control: 0.0,
                            light_samples: 1.0,
                            point: s.shadow_origin,
                        };
                        let start = PathStart {
                            ray,
                            first: hit,
                            depth: 1,
                            prev,
                            camera: false,
                        };
                        let with = self.radiance(start, sampler, settings);
                        delta += bs.weight * with - lights;
                    }
                }
            }
        }
        (delta, without)
    }

    /// The lecture's holdout visibility: fraction of N light samples not blocked.
    fn holdout_visibility(&self, s: &Shading, rng: &mut Rng) -> f32 {
        const N: u32 = 8;
        let mut visible = 0u32;
        let mut total = 0u32;
        for _ in 0..N {
            let sample = match (&self.sun, &self.environment) {
                (Some(sun), Some(env)) => {
                    if rng.next_f32() < 0.5 {
                        Some(sun.sample(rng.next_2d()).wi)
                    } else {
                        env.sample_rng(rng).map(|l| l.wi)
                    }
                }
                (Some(sun), None) => Some(sun.sample(rng.next_2d()).wi),
                (None, Some(env)) => env.sample_rng(rng).map(|l| l.wi),
                (None, None) => None,
            };
            let Some(wi) = sample else { continue };
            if wi.dot(s.ng) <= 0.0 {
                continue;
            }
            total += 1;
            let blocked = self.geometry.occluded(&Ray::infinite(s.shadow_origin, wi))
                && !self.blocked_by_holdout_beyond(s.shadow_origin, wi);
            if !blocked {
                visible += 1;
            }
        }
        if total == 0 {
            1.0
        } else {
            visible as f32 / total as f32
        }
    }

    /// The light the scene's lamps and emissive shapes shed on a holdout point, for the
    /// lecture's estimator, which has no rendering without objects to scale it by: one
    /// local-light sample through the holdout material's own reflectance, without MIS (no
    /// BSDF ray counts the lamps here).
    fn holdout_lamps(
        &self,
        s: &Shading,
        sampler: &mut PathSampler,
        settings: &RenderSettings,
    ) -> Vec3A {
        let Some(ls) = self.sample_local_light(s.shadow_origin, sampler) else {
            return Vec3A::ZERO;
        };
        let light_only = RenderSettings {
            mis: false,
            ..*settings
        };
        self.light_sample_contribution(s, &ls, &light_only, SampleCounts::ONE)
    }

    /// One camera sample, given its camera ray's nearest hit `hit`
    /// (`self.geometry.intersect(&ray)`, or the same from a packet): what it saw, and the
    /// first surface it hit (for the film's albedo, normal and depth layers).
    pub(crate) fn camera_sample(
        &self,
        ray: Ray,
        hit: Option<Hit>,
        sampler: &mut PathSampler,
        settings: &RenderSettings,
    ) -> (CameraSample, Option<FirstHit>) {
        let first = hit.as_ref().map(|h| FirstHit {
            albedo: self.materials[h.shape as usize].albedo(),
            normal: if h.shading_normal.dot(ray.dir) > 0.0 {
                -h.shading_normal
            } else {
                h.shading_normal
            },
            depth: h.t * ray.dir.length(),
        });
        (
            self.camera_sample_seeing(ray, hit, sampler, settings),
            first,
        )
    }

    fn camera_sample_seeing(
        &self,
        ray: Ray,
        hit: Option<Hit>,
        sampler: &mut PathSampler,
        settings: &RenderSettings,
    ) -> CameraSample {
        let camera_prev = Previous {
            pdf: 0.0,
            delta: true,
            upper_env: false,
            env_control: 0.0,
            light_samples: 1.0,
            point: ray.origin,
        };
        match hit {
            Some(hit) if self.holdout[hit.shape as usize] => {
                let background = self
                    .background
                    .as_ref()
                    .map(|b| b.eval(ray.dir))
                    .unwrap_or_else(|| self.escaped(ray.dir, camera_prev, settings, false));
                let s = self.shade(&hit, ray.dir, settings);
                let (delta, without, lamps) = match settings.holdout {
                    HoldoutMode::Differential => {
                        let (delta, without) = self.holdout_difference(&s, sampler, settings);
                        (delta, without, Vec3A::ZERO)
                    }
                    HoldoutMode::Lecture => {
                        // `L_N = B V̄` as the film's ratio `B (1 + Σδ / Σw)` with
                        // `δ = B (V − 1)`, `w = B`: the sample's own `B V`, in radiance.
                        let v = self.holdout_visibility(&s, &mut sampler.rng);
                        let lamps = self.holdout_lamps(&s, sampler, settings);
                        (background * (v - 1.0), background, lamps)
                    }
                };
                CameraSample::Holdout {
                    background,
                    delta,
                    without,
                    lamps,
                }
            }
            Some(hit) => {
                let start = PathStart {
                    ray,
                    first: Some(hit),
                    depth: 0,
                    prev: camera_prev,
                    camera: true,
                };
                CameraSample::Object(self.radiance(start, sampler, settings))
            }
            None => CameraSample::Background(self.escaped(ray.dir, camera_prev, settings, true)),
        }
    }
}

/// The random numbers of one camera sample's path: its stream and the bounce whose named
/// dimensions ([`Dimension::at`]) the next draws take.
pub(crate) struct PathSampler<'a> {
    /// The (pixel, sample) stream; unnamed draws (the lecture's loops) take its PCG part.
    pub rng: Rng,
    /// The current bounce (0: the surface the camera ray hit).
    pub bounce: u32,
    /// The pixel's probed visibility of the environment ([`RenderScene::probe_visibility`];
    /// 0: no control variate).
    pub visibility: f32,
    /// The render's visibility cache, for the control variate past the camera's hit
    /// ([`RenderScene::visibility_cache`]; `None`: none there).
    pub cache: Option<&'a VisibilityCache>,
}

impl<'a> PathSampler<'a> {
    /// A path's sampler at bounce 0.
    pub(crate) fn new(rng: Rng, cache: Option<&'a VisibilityCache>) -> Self {
        Self {
            rng,
            bounce: 0,
            visibility: 0.0,
            cache,
        }
    }

    /// Branch `k` of `n` at the current bounce ([`Rng::branch`]).
    fn branch(&self, k: u32, n: u32) -> Self {
        Self {
            rng: self.rng.branch(k, n),
            bounce: self.bounce,
            visibility: self.visibility,
            cache: self.cache,
        }
    }

    fn get_1d(&mut self, use_: SampleUse) -> f32 {
        self.rng.get_1d(Dimension::at(use_, self.bounce))
    }

    fn get_2d(&mut self, use_: SampleUse) -> [f32; 2] {
        self.rng.get_2d(Dimension::at(use_, self.bounce))
    }

    fn get_2d_bits(&mut self, use_: SampleUse) -> [u32; 2] {
        self.rng.get_2d_bits(Dimension::at(use_, self.bounce))
    }
}

/// The shadow ray towards a light sample: to the sampled point, stopping short of it by a
/// relative 10⁻³ so that an emitter's own surface does not block it, or unbounded towards
/// the sun and the environment.
fn shadow_ray(origin: Vec3A, ls: &LightSample) -> Ray {
    if ls.distance.is_finite() {
        Ray::new(origin, ls.wi, ls.distance * (1.0 - 1e-3))
    } else {
        Ray::infinite(origin, ls.wi)
    }
}

/// The shading normal `ns` of an opaque surface, turned towards its geometric normal `ng`
/// (both on the side of the unit outgoing direction `wo`, `wo · ng ≥ 0`) as far as needed
/// for `wo` to lie well inside its hemisphere: `wo · n ≥ wo · ng / 4`. Interpolated vertex
/// normals tilt away from a viewer near a silhouette, and a `wo` below the shading
/// hemisphere has no reflection at all (`f = 0` in the shading frame), so those pixels went
/// black. The normal `n(t) = normalize((1 − t) ns + t ng)` with the smallest `t ∈ [0, 1]`
/// that meets the bound is continuous in `wo` and never further from `ng` than `ns` was,
/// which keeps a lower bound on what the surface reflects (the analytic silhouette test).
/// In the spirit of Keller et al. 2017 ("The Iray Light Transport Simulation and Rendering
/// System", arXiv:1705.01263, local shading normal adaption), which bends the shading
/// normal so that the mirror direction stays above the surface; here the condition is on
/// `wo`, what a diffuse or rough surface needs.
fn bend_towards_viewer(ns: Vec3A, ng: Vec3A, wo: Vec3A) -> Vec3A {
    let (a, b) = (wo.dot(ns), wo.dot(ng));
    let target = 0.25 * b;
    if a >= target || b <= 0.0 {
        return ns;
    }
    // (1 − t) a + t b = target, for the unnormalised blend; a < target < b.
    let t = (target - a) / (b - a);
    ((1.0 - t) * ns + t * ng).normalize_or(ng)
}

/// What one camera sample saw.
pub(crate) enum CameraSample {
    /// A synthetic object: its radiance.
    Object(Vec3A),
    /// The environment directly.
    Background(Vec3A),
    /// A holdout: the photograph behind it, one sample each of `L_with − L_without` and
    /// `L_without` (their ratio over the pixel's samples scales the photograph), and light
    /// added as it is (the lamps on a lecture-mode holdout).
    Holdout {
        background: Vec3A,
        delta: Vec3A,
        without: Vec3A,
        lamps: Vec3A,
    },
}

/// The first surface a camera ray hit, for the film's auxiliary layers.
pub(crate) struct FirstHit {
    /// The material's albedo ([`Material::albedo`]).
    pub albedo: Vec3A,
    /// Unit shading normal, world frame, facing the camera.
    pub normal: Vec3A,
    /// Distance from the camera, m.
    pub depth: f32,
}

pub use crate::cpu::{
    render, render_adaptive, render_spread, spread_minimum, AdaptiveSampling, SPREAD_CAP,
};
pub use crate::film::RenderOutput;
