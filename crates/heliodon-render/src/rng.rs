//! Deterministic random numbers: every (pixel, sample) gets its own stream derived from the
//! scene seed, so an image is the same for a seed whatever the number of threads or the order
//! in which tiles are rendered.
//!
//! The render loop's streams ([`Rng::for_pixel_sample`]) draw their named sample
//! dimensions ([`Dimension`]: the camera's filter offset, then per bounce the sun, light
//! choice, local-light point, environment, BSDF direction and lobe, and Russian roulette,
//! in fixed slots) from a shuffled, Owen-scrambled Sobol' sequence (Burley 2020, "Practical
//! Hash-based Owen Scrambling", JCGT 9(4), §3–4: each dimension is one "padded" 1-D or 2-D
//! dimension, the sample index shuffled per pixel and dimension by a nested uniform
//! scramble, the first two Sobol' dimensions scrambled the same way). As in pbrt-v4's
//! samplers (`base/sampler.h`: `Get1D`, `Get2D`, `GetPixel2D` with a dimension per use), a
//! use's numbers do not depend on which other draws happened before it, so adding a light
//! or skipping a lobe choice does not shift every later dimension. The samples of one
//! pixel stratify every such dimension (for a power-of-two sample count the 2-D points of
//! one dimension form a (0, m, 2)-net) while each point stays uniformly distributed, so
//! estimates stay unbiased with less variance than independent samples. Dimensions past
//! [`SOBOL_DIMENSIONS`] (deep bounces) and the unnamed draws ([`Rng::next_f32`],
//! [`Rng::next_2d`]: loops of the lecture's estimators) are PCG.

/// SplitMix64 finaliser (Steele, Lea & Flood 2014, "Fast splittable pseudorandom number
/// generators"): a bijective 64-bit hash with good avalanche, used to derive stream seeds.
fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// What a sample dimension is used for at one bounce ([`Dimension::at`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SampleUse {
    /// A direction in the sun's disk (2-D).
    Sun = 0,
    /// Which local light to sample (1-D).
    LightChoice = 1,
    /// A point on the chosen local light (2-D).
    LocalLight = 2,
    /// Which triangle of an emissive mesh (1-D).
    LocalLightTriangle = 3,
    /// A direction from the environment's tables (2-D, 32-bit).
    Environment = 4,
    /// The BSDF's sampled direction (2-D).
    Bsdf = 5,
    /// The BSDF's lobe (reflection or transmission, 1-D).
    BsdfLobe = 6,
    /// Russian roulette (1-D).
    Roulette = 7,
}

/// Slots per bounce, one per [`SampleUse`].
const USES_PER_BOUNCE: u32 = 8;

/// A named sample dimension of a render stream: the camera's filter offset, or one
/// [`SampleUse`] at one bounce (bounce 0 is the surface the camera ray hits).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Dimension(u32);

impl Dimension {
    /// The offset of the camera ray in the pixel, drawn from the reconstruction filter
    /// (2-D).
    pub const FILTER: Dimension = Dimension(0);

    /// The dimension of `use_` at `bounce`.
    pub const fn at(use_: SampleUse, bounce: u32) -> Dimension {
        Dimension(
            1 + bounce
                .saturating_mul(USES_PER_BOUNCE)
                .saturating_add(use_ as u32),
        )
    }
}

/// Dimensions of a [`Rng::for_pixel_sample`] stream drawn from the scrambled Sobol'
/// sequence: the filter and the first two bounces; deeper ones are PCG, where the
/// stratification no longer lowers the error measurably (bench/mitsuba).
pub const SOBOL_DIMENSIONS: u32 = 1 + 2 * USES_PER_BOUNCE;

/// The Laine–Karras permutation (Burley 2020, §3, after Laine & Karras 2011,
/// "Stratified sampling for stochastic transparency"): a hash in which each output bit
/// depends only on the same and lower input bits, so that on bit-reversed values it acts
/// as a nested uniform (Owen) scramble.
fn laine_karras(mut x: u32, seed: u32) -> u32 {
    x = x.wrapping_add(seed);
    x ^= x.wrapping_mul(0x6c50_b47c);
    x ^= x.wrapping_mul(0xb82f_1e52);
    x ^= x.wrapping_mul(0xc7af_e638);
    x ^= x.wrapping_mul(0x8d22_f6e6);
    x
}

/// Bit-reversed second Sobol' dimension of the index bits of one byte: entry `b` of table
/// `k` is `reverse(sobol₂(b · 2^(8k)))`. The second dimension's generator matrix is the
/// binary Pascal matrix (Sobol' 1967; Joe & Kuo 2008, direction numbers 1, 3, 5, 15, …),
/// whose column `j + 1` is column `j` xor itself shifted by one; it is linear over GF(2),
/// so the value of an index is the xor of its four bytes' entries.
const SOBOL_SECOND_REVERSED: [[u32; 256]; 4] = {
    // Reversed direction numbers: v_0 = 1, v_{j+1} = v_j ^ (v_j << 1).
    let mut columns = [0u32; 32];
    let mut v = 1u32;
    let mut j = 0;
    while j < 32 {
        columns[j] = v;
        v ^= v << 1;
        j += 1;
    }
    let mut tables = [[0u32; 256]; 4];
    let mut k = 0;
    while k < 4 {
        let mut b = 0;
        while b < 256 {
            let mut r = 0u32;
            let mut bit = 0;
            while bit < 8 {
                if b & (1 << bit) != 0 {
                    r ^= columns[8 * k + bit];
                }
                bit += 1;
            }
            tables[k][b] = r;
            b += 1;
        }
        k += 1;
    }
    tables
};

/// `reverse(sobol₂(i))`, from [`SOBOL_SECOND_REVERSED`].
fn sobol_second_reversed(i: u32) -> u32 {
    let t = &SOBOL_SECOND_REVERSED;
    t[0][(i & 0xff) as usize]
        ^ t[1][((i >> 8) & 0xff) as usize]
        ^ t[2][((i >> 16) & 0xff) as usize]
        ^ t[3][(i >> 24) as usize]
}

/// 32 random bits as a float in [0, 1) with 24 of them (never 1.0).
fn bits_to_unit(b: u32) -> f32 {
    (b >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// The Sobol' part of a render stream: the bit-reversed sample index and the pixel seed.
#[derive(Clone, Copy, Debug)]
struct Sobol {
    reversed_index: u32,
    seed: u64,
}

impl Sobol {
    /// Dimension `d`'s seed and its shuffled sample index, or `None` past
    /// [`SOBOL_DIMENSIONS`]. The shuffle is the nested uniform scramble of the index
    /// (Burley 2020, §4), `reverse(LK(reverse(i)))`, with the reversal of `i` done once
    /// per stream.
    #[inline]
    fn index(&self, d: Dimension) -> Option<(u64, u32)> {
        if d.0 >= SOBOL_DIMENSIONS {
            return None;
        }
        let h = splitmix64(self.seed ^ u64::from(d.0).wrapping_mul(0x9E37_79B9));
        Some((
            h,
            laine_karras(self.reversed_index, h as u32).reverse_bits(),
        ))
    }

    /// Dimension `d`'s first coordinate as a 32-bit fraction: the scrambled first Sobol'
    /// dimension `reverse(LK(reverse(reverse(i))))` = `reverse(LK(i))`.
    #[inline]
    fn get_1d(&self, d: Dimension) -> Option<u32> {
        let (h, i) = self.index(d)?;
        Some(laine_karras(i, (h >> 32) as u32).reverse_bits())
    }

    /// Dimension `d`'s 2-D point as 32-bit fractions.
    #[inline]
    fn get_2d(&self, d: Dimension) -> Option<[u32; 2]> {
        let (h, i) = self.index(d)?;
        let h2 = splitmix64(h);
        Some([
            laine_karras(i, (h >> 32) as u32).reverse_bits(),
            laine_karras(sobol_second_reversed(i), h2 as u32).reverse_bits(),
        ])
    }
}

/// PCG32 (O'Neill 2014, "PCG: A family of simple fast space-efficient statistically good
/// algorithms for random number generation", XSH RR 64/32 variant), optionally with a
/// scrambled Sobol' sequence for the first dimensions (module docs).
#[derive(Clone, Debug)]
pub struct Rng {
    state: u64,
    increment: u64,
    sobol: Option<Sobol>,
}

impl Rng {
    /// The stream for one sample of one pixel of one frame.
    pub fn for_sample(seed: u64, pixel: u64, sample: u64) -> Self {
        let s = splitmix64(seed ^ splitmix64(pixel ^ splitmix64(sample)));
        let increment = (splitmix64(s ^ 0xDA94_2042_E4DD_58B5) << 1) | 1;
        let mut rng = Self {
            state: 0,
            increment,
            sobol: None,
        };
        rng.next_u32();
        rng.state = rng.state.wrapping_add(s);
        rng.next_u32();
        rng
    }

    /// The stream of sample `sample` of pixel `pixel` for the render loop: the PCG stream of
    /// [`Rng::for_sample`] behind the named dimensions of a scrambled Sobol' sequence
    /// shared by the pixel's samples (module docs). The samples of a pixel are stratified
    /// against each other when `sample` runs over `0..n`.
    pub fn for_pixel_sample(seed: u64, pixel: u64, sample: u64) -> Self {
        let mut rng = Self::for_sample(seed, pixel, sample);
        rng.sobol = Some(Sobol {
            reversed_index: (sample as u32).reverse_bits(),
            seed: splitmix64(splitmix64(seed) ^ pixel),
        });
        rng
    }

    /// The stream of branch `k` of `n` that a sample splits into (`k < n`): its named
    /// dimensions take Sobol' index `i n + k` of the pixel's sequence, where `i` is the
    /// sample's own, so that the branches of one sample stratify each other and, over the
    /// pixel's samples `0..m`, the `m n` branches stratify as `m n` samples would (for
    /// power-of-two counts, a (0, log₂ mn, 2)-net in each 2-D dimension; the index scramble
    /// maps aligned blocks of indices to aligned blocks). The PCG part is a stream of its own,
    /// derived from this one's and `k`. A stream without Sobol' dimensions branches into PCG
    /// streams only.
    pub fn branch(&self, k: u32, n: u32) -> Self {
        let s = splitmix64(self.state ^ splitmix64(self.increment ^ (u64::from(k) + 1)));
        let increment = (splitmix64(s ^ 0xDA94_2042_E4DD_58B5) << 1) | 1;
        let mut rng = Self {
            state: s,
            increment,
            sobol: self.sobol.map(|sobol| Sobol {
                reversed_index: sobol
                    .reversed_index
                    .reverse_bits()
                    .wrapping_mul(n)
                    .wrapping_add(k)
                    .reverse_bits(),
                seed: sobol.seed,
            }),
        };
        rng.next_u32();
        rng
    }

    /// Dimension `d` as two uniform 32-bit numbers (PCG past the Sobol' dimensions or on a
    /// stream without them).
    pub fn get_2d_bits(&mut self, d: Dimension) -> [u32; 2] {
        match self.sobol.as_ref().and_then(|s| s.get_2d(d)) {
            Some(p) => p,
            None => [self.next_u32(), self.next_u32()],
        }
    }

    /// What [`Rng::get_2d_bits`] will give for dimension `d` where that is a Sobol'
    /// dimension (`None` for PCG ones, whose numbers depend on the draws before them),
    /// without drawing: for looking ahead (prefetching what a draw will read).
    pub fn peek_2d_bits(&self, d: Dimension) -> Option<[u32; 2]> {
        self.sobol.as_ref().and_then(|s| s.get_2d(d))
    }

    /// Dimension `d` as a uniform float in [0, 1) with 24 random bits (never 1.0).
    pub fn get_1d(&mut self, d: Dimension) -> f32 {
        match self.sobol.as_ref().and_then(|s| s.get_1d(d)) {
            Some(x) => bits_to_unit(x),
            None => bits_to_unit(self.next_u32()),
        }
    }

    /// Dimension `d` as two uniform floats in [0, 1).
    pub fn get_2d(&mut self, d: Dimension) -> [f32; 2] {
        let [a, b] = self.get_2d_bits(d);
        [bits_to_unit(a), bits_to_unit(b)]
    }

    /// Two uniform 32-bit numbers from the PCG stream (no named dimension).
    pub fn next_2d_bits(&mut self) -> [u32; 2] {
        [self.next_u32(), self.next_u32()]
    }

    /// The next 32 random bits (PCG; not a Sobol' dimension).
    pub fn next_u32(&mut self) -> u32 {
        let old = self.state;
        self.state = old
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(self.increment);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }

    /// A uniform float in [0, 1) with 24 random bits (never 1.0), from the PCG stream.
    pub fn next_f32(&mut self) -> f32 {
        bits_to_unit(self.next_u32())
    }

    /// Two uniform floats in [0, 1) from the PCG stream.
    pub fn next_2d(&mut self) -> [f32; 2] {
        [self.next_f32(), self.next_f32()]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_deterministic_and_distinct() {
        let a: Vec<u32> = {
            let mut r = Rng::for_sample(1, 2, 3);
            (0..8).map(|_| r.next_u32()).collect()
        };
        let b: Vec<u32> = {
            let mut r = Rng::for_sample(1, 2, 3);
            (0..8).map(|_| r.next_u32()).collect()
        };
        let c: Vec<u32> = {
            let mut r = Rng::for_sample(1, 2, 4);
            (0..8).map(|_| r.next_u32()).collect()
        };
        assert_eq!(a, b);
        assert_ne!(a, c);
    }

    /// The 16 samples of a pixel in each Sobol' dimension form a (0, 4, 2)-net: one point
    /// in each of the 16 cells of every 2^a × 2^(4−a) grid (the definition, Niederreiter
    /// 1992, Def. 4.1); in 1-D one in each sixteenth. Over many pixels the points are
    /// uniform (mean ½, each coordinate); past the Sobol' dimensions the stream is PCG.
    #[test]
    fn pixel_streams_are_stratified_nets() {
        let n = 16u64;
        let (mut sum, mut count) = ([0.0f64; 2], 0u32);
        let dimensions = [
            Dimension::FILTER,
            Dimension::at(SampleUse::Sun, 0),
            Dimension::at(SampleUse::Bsdf, 0),
            Dimension::at(SampleUse::Environment, 1),
            Dimension::at(SampleUse::Roulette, 1),
        ];
        for pixel in 0..64u64 {
            let mut rngs: Vec<Rng> = (0..n).map(|s| Rng::for_pixel_sample(9, pixel, s)).collect();
            for d in dimensions {
                let points: Vec<[f32; 2]> = rngs.iter_mut().map(|r| r.get_2d(d)).collect();
                for a in 0..=4 {
                    let (gx, gy) = (1u32 << a, 1u32 << (4 - a));
                    let mut cells = vec![0u32; 16];
                    for p in &points {
                        let (cx, cy) = ((p[0] * gx as f32) as u32, (p[1] * gy as f32) as u32);
                        cells[(cy * gx + cx) as usize] += 1;
                        sum[0] += f64::from(p[0]);
                        sum[1] += f64::from(p[1]);
                        count += 1;
                    }
                    assert!(cells.iter().all(|&c| c == 1), "{pixel} {a}: {cells:?}");
                }
                let ones: Vec<f32> = rngs.iter_mut().map(|r| r.get_1d(d)).collect();
                let mut cells = vec![0u32; 16];
                for x in ones {
                    cells[(x * 16.0) as usize] += 1;
                }
                assert!(cells.iter().all(|&c| c == 1), "{cells:?}");
            }
        }
        // Mean of 64 · 5 · 5 · 16 stratified points: well within 1 % of ½.
        for s in sum {
            assert!((s / f64::from(count) - 0.5).abs() < 0.01);
        }
        // Beyond the Sobol' dimensions: the PCG stream of `for_sample`.
        let mut a = Rng::for_pixel_sample(1, 2, 3);
        let mut b = Rng::for_sample(1, 2, 3);
        assert_eq!(a.get_1d(Dimension::at(SampleUse::Bsdf, 2)), b.next_f32());
    }

    /// The branches of a pixel's samples stratify as that many samples would: 4 samples of 4
    /// branches each give, in each Sobol' dimension, the (0, 4, 2)-net of 16 samples (the
    /// same points as samples 0..16, in another order), each sample's branches one point in
    /// each quarter of [0, 1) in 1-D; their PCG streams differ from each other and from the
    /// sample's.
    #[test]
    fn branches_stratify_as_samples() {
        let d = Dimension::at(SampleUse::Bsdf, 1);
        for pixel in 0..16u64 {
            let mut branched: Vec<[u32; 2]> = (0..4u64)
                .flat_map(|s| {
                    let rng = Rng::for_pixel_sample(3, pixel, s);
                    let quarters: Vec<u32> = (0..4)
                        .map(|k| rng.branch(k, 4).get_1d(d))
                        .map(|x| (x * 4.0) as u32)
                        .collect();
                    let mut sorted = quarters.clone();
                    sorted.sort_unstable();
                    assert_eq!(sorted, [0, 1, 2, 3], "{pixel} {s}: {quarters:?}");
                    (0..4).map(move |k| rng.branch(k, 4).get_2d_bits(d))
                })
                .collect();
            let mut samples: Vec<[u32; 2]> = (0..16u64)
                .map(|s| Rng::for_pixel_sample(3, pixel, s).get_2d_bits(d))
                .collect();
            branched.sort_unstable();
            samples.sort_unstable();
            assert_eq!(branched, samples, "{pixel}");
        }
        let rng = Rng::for_pixel_sample(3, 4, 5);
        let mut streams: Vec<u32> = (0..4)
            .map(|k| rng.branch(k, 4).next_u32())
            .chain([rng.clone().next_u32()])
            .collect();
        streams.sort_unstable();
        streams.dedup();
        assert_eq!(streams.len(), 5);
    }

    /// A named dimension's numbers do not depend on the draws before it (pbrt-v4's
    /// dimension-per-use sampling): the BSDF's point at bounce 0 is the same whether or
    /// not the lights were drawn first, and distinct uses and bounces differ.
    #[test]
    fn named_dimensions_do_not_depend_on_call_order() {
        let bsdf = Dimension::at(SampleUse::Bsdf, 0);
        let mut plain = Rng::for_pixel_sample(5, 6, 7);
        let want = plain.get_2d(bsdf);
        let mut busy = Rng::for_pixel_sample(5, 6, 7);
        busy.get_2d(Dimension::at(SampleUse::Sun, 0));
        busy.get_1d(Dimension::at(SampleUse::LightChoice, 0));
        busy.next_2d();
        assert_eq!(busy.get_2d(bsdf), want);
        let other = Rng::for_pixel_sample(5, 6, 7).get_2d(Dimension::at(SampleUse::Bsdf, 1));
        assert_ne!(other, want);
        let sun = Rng::for_pixel_sample(5, 6, 7).get_2d(Dimension::at(SampleUse::Sun, 0));
        assert_ne!(sun, want);
    }

    /// The byte tables give the second Sobol' dimension: with direction numbers
    /// v₁ = ½, v₂ = ¾, v₃ = ⅝ (Joe & Kuo 2008: m = 1, 3, 5) and point i the xor of the
    /// vⱼ of i's set bits (no Gray code), the first points are 0, ½, ¾, ¼, ⅝, ⅛, ⅜, ⅞.
    #[test]
    fn second_sobol_dimension() {
        let expect = [0.0, 0.5, 0.75, 0.25, 0.625, 0.125, 0.375, 0.875];
        for (i, e) in expect.iter().enumerate() {
            let x = sobol_second_reversed(i as u32).reverse_bits();
            assert_eq!(f64::from(x) / 4_294_967_296.0, *e, "point {i}");
        }
        // A high bit: index 2^24 alone gives the 25th direction number, reversed.
        let mut v = 1u32 << 31;
        for _ in 0..24 {
            v ^= v >> 1;
        }
        assert_eq!(sobol_second_reversed(1 << 24).reverse_bits(), v);
    }

    #[test]
    fn floats_are_uniform_in_the_unit_interval() {
        let mut r = Rng::for_sample(7, 0, 0);
        let n = 100_000;
        let mut sum = 0.0f64;
        let mut bins = [0u32; 10];
        for _ in 0..n {
            let v = r.next_f32();
            assert!((0.0..1.0).contains(&v));
            sum += f64::from(v);
            bins[(v * 10.0) as usize] += 1;
        }
        // Mean 1/2 with standard error 1/√(12 n) ≈ 9e-4.
        assert!((sum / f64::from(n) - 0.5).abs() < 4e-3);
        // Each decile holds 10 % ± 5σ (σ = √(n·0.1·0.9) ≈ 95).
        assert!(
            bins.iter().all(|&b| (b as i32 - 10_000).abs() < 500),
            "{bins:?}"
        );
    }
}
