// Tone mapping in the page, from linear RGB radiance (W·m⁻²·sr⁻¹) to display pixels, so
// that exposure, γ and the operator change without a new render. The formulas follow
// heliodon-image's operators (crates/heliodon-image/src/tonemap/) at their default
// parameters; "Save PNG" applies those Rust operators to the same radiance.

/** RGBE pixels (Ward 1991) after a 32-byte header → Float32Array of RGB radiance. */
export function decodeRgbe(bytes, offset, pixels) {
  const out = new Float32Array(pixels * 3);
  for (let i = 0; i < pixels; i++) {
    const j = offset + 4 * i;
    const e = bytes[j + 3];
    if (e === 0) continue;
    const f = Math.pow(2, e - 136);
    out[3 * i] = (bytes[j] + 0.5) * f;
    out[3 * i + 1] = (bytes[j + 1] + 0.5) * f;
    out[3 * i + 2] = (bytes[j + 2] + 0.5) * f;
  }
  return out;
}

/** Rec. 709 luminance (the lecture's Y = 0.2126 R + 0.7152 G + 0.0722 B). */
const luminance = (r, g, b) => 0.2126 * r + 0.7152 * g + 0.0722 * b;

/** IEC 61966-2-1 sRGB encoding of a linear value in [0, 1]. */
function srgb(v) {
  return v <= 0.0031308 ? 12.92 * v : 1.055 * Math.pow(v, 1 / 2.4) - 0.055;
}

/** The lecture's display gamma (press '*'). */
export const LECTURE_GAMMA = 1.8;

// ACES: Hill's fit, sRGB → AP1-ish input and output matrices (heliodon-image aces.rs).
const ACES_IN = [[0.59719, 0.35458, 0.04823], [0.076, 0.90834, 0.01566], [0.0284, 0.13383, 0.83777]];
const ACES_OUT = [[1.60475, -0.53108, -0.07367], [-0.10208, 1.10813, -0.00605], [-0.00327, -0.07276, 1.07602]];
const hill = (v) => (v * (v + 0.0245786) - 0.000090537) / (v * (0.983729 * v + 0.432951) + 0.238081);
const mul = (m, v) => [0, 1, 2].map((i) => m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2]);

/** Operators the page implements; `lecture` ones show linear values until '*'. */
export const OPERATORS = {
  "reinhard2002": { lecture: false },
  "aces": { lecture: false },
  "scale-gamma": { lecture: true },
  "exponential": { lecture: true },
};

/**
 * Maps `radiance` (n RGB pixels) into `rgba` (n RGBA bytes).
 * options: { operator, exposureEv, gamma18 }.
 */
export function toneMap(radiance, n, rgba, { operator, exposureEv, gamma18 }) {
  const gain = Math.pow(2, exposureEv);
  const lecture = OPERATORS[operator]?.lecture ?? false;
  // The display transfer: sRGB, or the lecture's γ 1.8; the lecture's own operators show
  // linear values until '*'.
  const encode = gamma18
    ? (v) => Math.pow(v, 1 / LECTURE_GAMMA)
    : lecture ? (v) => v : srgb;
  let curve;
  if (operator === "reinhard2002") {
    // Reinhard et al. 2002, eqs. 1–4: key a = 0.18 · 2^EV (so the exposure control acts
    // on a self-metering operator) over the log-average of the lit pixels (δ = 1e-6),
    // L_white = the largest scaled luminance; colour by luminance ratio.
    let sum = 0, lit = 0, max = 0;
    for (let i = 0; i < n; i++) {
      const l = luminance(radiance[3 * i], radiance[3 * i + 1], radiance[3 * i + 2]);
      if (l > 0) { sum += Math.log(1e-6 + l); lit++; }
      if (l > max) max = l;
    }
    const logAverage = lit > 0 ? Math.exp(sum / lit) : 1e-6;
    const scale = 0.18 / logAverage;
    const white = max > 0 ? gain * max * scale : Infinity;
    const w2 = white * white;
    curve = (r, g, b) => {
      const l = luminance(r, g, b);
      if (!(l > 0)) return [0, 0, 0];
      const ls = l * scale;
      const out = (ls * (1 + ls / w2)) / (1 + ls);
      const k = out / l;
      return [r * k, g * k, b * k];
    };
  } else if (operator === "aces") {
    curve = (r, g, b) => mul(ACES_OUT, mul(ACES_IN, [r, g, b]).map(hill));
  } else if (operator === "scale-gamma") {
    // The lecture's "simplistic tone mapping", s = 0.03 for the sun and sky.
    curve = (r, g, b) => [0.03 * r, 0.03 * g, 0.03 * b];
  } else {
    // Ferschin's exponential mapping: 1 − e^(−C).
    curve = (r, g, b) => [1 - Math.exp(-r), 1 - Math.exp(-g), 1 - Math.exp(-b)];
  }
  for (let i = 0; i < n; i++) {
    const c = curve(gain * radiance[3 * i], gain * radiance[3 * i + 1], gain * radiance[3 * i + 2]);
    for (let k = 0; k < 3; k++) {
      const v = c[k] > 0 ? Math.min(c[k], 1) : 0;
      rgba[4 * i + k] = Math.round(255 * encode(v));
    }
    rgba[4 * i + 3] = 255;
  }
}
