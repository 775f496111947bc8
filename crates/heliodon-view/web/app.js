// The heliodon view page: controls in, linear frames out over one WebSocket, tone mapped
// here (tonemap.js) so the display changes without a new render.
import { decodeRgbe, toneMap, OPERATORS } from "./tonemap.js";

const HEADER_BYTES = 32;
const FLAG_PREVIEW = 1;
const $ = (id) => document.getElementById(id);

// A few named places: latitude, longitude (degrees, east positive), standard UTC offset.
const PLACES = [
  ["DTU, Kongens Lyngby", 55.7858, 12.5233, "+01:00"],
  ["Tromsø", 69.6492, 18.9553, "+01:00"],
  ["Quito", -0.1807, -78.4678, "-05:00"],
  ["Singapore", 1.3521, 103.8198, "+08:00"],
  ["Cape Town", -33.9249, 18.4241, "+02:00"],
  ["Sydney", -33.8688, 151.2093, "+10:00"],
  ["Reykjavík", 64.1466, -21.9426, "+00:00"],
  ["Phoenix", 33.4484, -112.074, "-07:00"],
];

const state = {
  params: null,
  generation: 0,
  shownGeneration: -1,
  radiance: null,
  width: 0,
  height: 0,
  spp: 0,
  preview: false,
  frames: 0,
  hud: null,
  saved: [],
  errors: [],
  sunTimes: null,
};
// For scripts and tests: what the page shows.
window.heliodon = state;

const token = new URLSearchParams(location.search).get("token") ?? "";
const socket = new WebSocket(`ws://${location.host}/ws?token=${encodeURIComponent(token)}`);
socket.binaryType = "arraybuffer";

const canvas = $("image");
const context = canvas.getContext("2d");
const scratch = document.createElement("canvas");

function display() {
  return {
    operator: $("operator").value || "reinhard2002",
    exposureEv: Number($("exposure").value),
    gamma18: $("gamma").checked,
  };
}

/** Tone maps the latest radiance into the canvas (no render involved). */
function draw() {
  if (!state.radiance) return;
  const n = state.width * state.height;
  const pixels = new ImageData(state.width, state.height);
  toneMap(state.radiance, n, pixels.data, display());
  if (state.width === canvas.width && state.height === canvas.height) {
    context.putImageData(pixels, 0, 0);
  } else {
    scratch.width = state.width;
    scratch.height = state.height;
    scratch.getContext("2d").putImageData(pixels, 0, 0);
    context.imageSmoothingEnabled = true;
    context.drawImage(scratch, 0, 0, canvas.width, canvas.height);
  }
}

function onFrame(buffer) {
  const bytes = new Uint8Array(buffer);
  const words = new DataView(buffer);
  const magic = String.fromCharCode(...bytes.slice(0, 4));
  if (magic !== "HLDN" || bytes.length < HEADER_BYTES) return;
  const word = (i) => words.getUint32(4 * i, true);
  const [generation, width, height, spp, flags] = [word(2), word(3), word(4), word(5), word(6)];
  if (generation !== state.generation) return; // a frame of a view already changed
  if (bytes.length !== HEADER_BYTES + 4 * width * height) return;
  state.radiance = decodeRgbe(bytes, HEADER_BYTES, width * height);
  state.width = width;
  state.height = height;
  state.spp = spp;
  state.preview = (flags & FLAG_PREVIEW) !== 0;
  state.shownGeneration = generation;
  state.frames++;
  if (!state.preview) {
    canvas.width = width;
    canvas.height = height;
  }
  $("hud-spp").textContent = String(spp);
  draw();
}

function send(message) {
  if (socket.readyState === WebSocket.OPEN) socket.send(JSON.stringify(message));
}

// Changes coalesce into at most one view per 25 ms, well inside the server's message rate
// (60 a second after a burst) however fast the display refreshes.
const VIEW_INTERVAL_MS = 25;
let pending = false;
let lastSent = 0;
function changed() {
  readControls();
  if (pending) return;
  pending = true;
  const wait = Math.max(0, lastSent + VIEW_INTERVAL_MS - performance.now());
  setTimeout(() => {
    pending = false;
    lastSent = performance.now();
    state.generation++;
    $("hud-spp").textContent = "0";
    send({ type: "view", generation: state.generation, params: state.params });
  }, wait);
}

function readControls() {
  const p = state.params;
  p.date = $("date").value || p.date;
  p.minutes = Number($("time").value);
  p.latitude_deg = Number($("lat").value);
  p.longitude_deg = Number($("lon").value);
  p.orientation_deg = Number($("orientation").value);
  p.sky_model = $("sky").value;
  p.turbidity = Number($("turbidity").value);
  p.sun = $("sun").checked;
  p.environment = $("panorama").value || null;
  p.environment_rotation_deg = Number($("panorama-rotation").value);
}

function writeControls() {
  const p = state.params;
  $("date").value = p.date;
  $("time").value = String(Math.round(p.minutes));
  $("lat").value = String(p.latitude_deg);
  $("lon").value = String(p.longitude_deg);
  $("orientation").value = String(p.orientation_deg);
  $("sky").value = p.sky_model;
  $("turbidity").value = String(p.turbidity);
  $("sun").checked = p.sun;
  $("panorama").value = p.environment ?? "";
  $("panorama-rotation").value = String(p.environment_rotation_deg);
}

const clock = (minutes) => {
  const m = Math.round(minutes);
  return `${String(Math.floor(m / 60)).padStart(2, "0")}:${String(m % 60).padStart(2, "0")}`;
};

/** The slider from dawn to dusk with sunrise, noon and sunset marked. */
function markDay(times) {
  state.sunTimes = times;
  const slider = $("time");
  const marks = $("marks");
  const labels = $("time-marks");
  marks.replaceChildren();
  labels.replaceChildren();
  let [lo, hi] = [0, 1439];
  if (times && !times.polar_day && !times.polar_night) {
    lo = Math.floor(times.civil_dawn ?? (times.sunrise ?? 60) - 60);
    hi = Math.ceil(times.civil_dusk ?? (times.sunset ?? 1380) + 60);
  }
  [lo, hi] = [Math.max(0, lo), Math.min(1439, hi)];
  const value = Number(slider.value);
  slider.min = String(lo);
  slider.max = String(hi);
  slider.value = String(Math.min(hi, Math.max(lo, value)));
  for (const [key, name] of [["sunrise", "sunrise"], ["solar_noon", "noon"], ["sunset", "sunset"]]) {
    const t = times?.[key];
    if (t == null) continue;
    const option = document.createElement("option");
    option.value = String(Math.round(t));
    option.label = name;
    marks.append(option);
    const span = document.createElement("span");
    span.textContent = `${name} ${clock(t)}`;
    span.style.left = `${(100 * (t - lo)) / Math.max(1, hi - lo)}%`;
    span.dataset.minutes = String(t);
    span.className = `mark-${key}`;
    labels.append(span);
  }
}

function onHud(hud) {
  if (hud.generation !== state.generation) return;
  state.hud = hud;
  const deg = (v) => (v == null ? "–" : `${v.toFixed(1)}°`);
  const lux = (v) => (v == null ? "–" : `${Math.round(v).toLocaleString("en")} lx`);
  $("hud-time").textContent = hud.time ?? "–";
  $("hud-elevation").textContent = deg(hud.sun_elevation_deg);
  $("hud-azimuth").textContent = deg(hud.sun_azimuth_deg);
  $("hud-direct").textContent = lux(hud.direct_horizontal_lux);
  $("hud-diffuse").textContent = lux(hud.diffuse_horizontal_lux);
}

socket.addEventListener("message", (event) => {
  if (event.data instanceof ArrayBuffer) return onFrame(event.data);
  const message = JSON.parse(event.data);
  switch (message.type) {
    case "hello": {
      state.params = message.params;
      for (const name of message.sky_models) $("sky").append(new Option(name, name));
      for (const name of message.operators.filter((o) => o in OPERATORS)) $("operator").append(new Option(name, name));
      for (const [name, lat, lon, offset] of PLACES) $("place").append(new Option(name, JSON.stringify([lat, lon, offset])));
      $("place").prepend(new Option("(the scene's place)", ""));
      $("place").value = "";
      markDay(message.sun_times);
      writeControls();
      $("status").textContent = `${message.scene}: rendering`;
      send({ type: "list_panoramas" });
      changed();
      break;
    }
    case "sun_times":
      if (message.generation === state.generation) markDay(message.sun_times);
      break;
    case "hud":
      onHud(message);
      break;
    case "panoramas":
      for (const file of message.files) $("panorama").append(new Option(file, file));
      if (state.params?.environment) $("panorama").value = state.params.environment;
      break;
    case "saved":
      state.saved.push(message);
      $("saved").textContent = `saved ${message.file} (${message.spp} spp)`;
      break;
    case "error":
      state.errors.push(message.message);
      $("status").textContent = `error: ${message.message}`;
      break;
  }
});
socket.addEventListener("close", (event) => {
  $("status").textContent = `disconnected${event.reason ? `: ${event.reason}` : ""}`;
});

for (const id of ["date", "time", "lat", "lon", "orientation", "sky", "turbidity", "sun", "panorama", "panorama-rotation"]) {
  $(id).addEventListener("input", changed);
}
$("place").addEventListener("change", () => {
  if (!$("place").value) return;
  const [lat, lon, offset] = JSON.parse($("place").value);
  $("lat").value = String(lat);
  $("lon").value = String(lon);
  state.params.utc_offset = offset;
  changed();
});
for (const id of ["exposure", "operator", "gamma"]) $(id).addEventListener("input", draw);

function save(what) {
  const d = display();
  send({ type: "save", what, operator: d.operator, exposure_ev: d.exposureEv, gamma18: d.gamma18 });
}
$("save-exr").addEventListener("click", () => save("exr"));
$("save-png").addEventListener("click", () => save("png"));
$("save-scene").addEventListener("click", () => save("scene"));

// Keys: '*' the lecture's γ 1.8, '+'/'-' exposure by a stop, '['/']' the time by 15 min.
document.addEventListener("keydown", (event) => {
  const target = event.target;
  if (target instanceof HTMLInputElement && (target.type === "number" || target.type === "date")) return;
  const exposure = $("exposure");
  const step = (input, by) => {
    const v = Math.min(Number(input.max), Math.max(Number(input.min), Number(input.value) + by));
    input.value = String(v);
  };
  if (event.key === "*") {
    $("gamma").checked = !$("gamma").checked;
    draw();
  } else if (event.key === "+" || event.key === "=") {
    step(exposure, 1);
    draw();
  } else if (event.key === "-") {
    step(exposure, -1);
    draw();
  } else if (event.key === "[" || event.key === "]") {
    step($("time"), event.key === "]" ? 15 : -15);
    changed();
  } else {
    return;
  }
  event.preventDefault();
});

// Mouse: drag to orbit the camera around its target, wheel to zoom.
let drag = null;
canvas.addEventListener("pointerdown", (event) => {
  drag = { x: event.clientX, y: event.clientY };
  canvas.setPointerCapture(event.pointerId);
});
canvas.addEventListener("pointermove", (event) => {
  if (!drag || !state.params) return;
  const c = state.params.camera;
  c.azimuth_deg = ((c.azimuth_deg - 0.4 * (event.clientX - drag.x) + 540) % 360) - 180;
  c.elevation_deg = Math.min(89, Math.max(-10, c.elevation_deg + 0.3 * (event.clientY - drag.y)));
  drag = { x: event.clientX, y: event.clientY };
  changed();
});
canvas.addEventListener("pointerup", () => { drag = null; });
canvas.addEventListener("wheel", (event) => {
  if (!state.params) return;
  event.preventDefault();
  const c = state.params.camera;
  c.distance = Math.min(1e4, Math.max(0.05, c.distance * Math.pow(1.1, Math.sign(event.deltaY))));
  changed();
}, { passive: false });
