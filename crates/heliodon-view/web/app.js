// The heliodon view page: controls in, linear frames out over one WebSocket, tone mapped
// here (tonemap.js) so the display changes without a new render.
import { decodeRgbe, toneMap, toneMapValues, effective, OPERATORS, defaultParams, paramOk } from "./tonemap.js";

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
  draws: 0,
  // Each operator's parameters as set in the page (null: "auto").
  toneParams: Object.fromEntries(Object.keys(OPERATORS).map((name) => [name, defaultParams(name)])),
  // For tests: the page's tone mapper on any linear image.
  toneMapValues: (data, w, h, options) => Array.from(toneMapValues(Float32Array.from(data), w, h, options)),
  effective,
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
  const operator = $("operator").value || "reinhard2002";
  return {
    operator,
    params: state.toneParams[operator] ?? {},
    exposureEv: Number($("exposure").value),
    gamma18: $("gamma").checked,
  };
}

/** The chosen operator's parameters as labelled controls (heliodon tonemap's names). */
function operatorControls() {
  const operator = $("operator").value;
  const box = $("operator-params");
  box.replaceChildren();
  for (const p of OPERATORS[operator]?.params ?? []) {
    const id = `tm-${p.name}`;
    const label = document.createElement("label");
    label.htmlFor = id;
    label.textContent = p.label;
    let input;
    if (p.kind === "select") {
      input = document.createElement("select");
      for (const o of p.options) input.append(new Option(o, o));
    } else {
      input = document.createElement("input");
      input.type = "number";
      input.step = String(p.step);
      input.min = String(p.min);
      input.max = String(p.max);
      if (p.optional) input.placeholder = "auto";
    }
    input.id = id;
    input.dataset.param = p.name;
    const value = state.toneParams[operator][p.name];
    input.value = value == null ? "" : String(value);
    input.addEventListener("input", () => {
      const raw = input.value.trim();
      const v = p.kind === "select" ? raw : raw === "" ? null : Number(raw);
      const ok = paramOk(p, v);
      input.setAttribute("aria-invalid", String(!ok));
      if (!ok) return;
      state.toneParams[operator][p.name] = v;
      draw();
    });
    box.append(label, input);
  }
}

/**
 * The scene's own `[tonemap]` (the server's `hello`: operator, parameters, exposure in EV)
 * as the page's starting tone mapping; an operator the page lacks, or a value outside its
 * parameter's domain, keeps the default.
 */
function startToneMapping(scene) {
  const known = scene && scene.operator in OPERATORS;
  $("operator").value = known ? scene.operator : "reinhard2002";
  if (!known) return;
  for (const p of OPERATORS[scene.operator].params) {
    if (!(p.name in scene.params)) continue;
    const raw = scene.params[p.name];
    const v = p.kind === "select" ? String(raw) : Number(raw);
    if (paramOk(p, v)) state.toneParams[scene.operator][p.name] = v;
  }
  if (Number.isFinite(scene.exposure_ev)) $("exposure").value = String(scene.exposure_ev);
}

/** Tone maps the latest radiance into the canvas (no render involved). */
function draw() {
  if (!state.radiance) return;
  const pixels = new ImageData(state.width, state.height);
  toneMap(state.radiance, state.width, state.height, pixels.data, display());
  state.draws++;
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
  aerosolControls();
  p.date = $("date").value || p.date;
  p.minutes = Number($("time").value);
  p.latitude_deg = Number($("lat").value);
  p.longitude_deg = Number($("lon").value);
  p.orientation_deg = Number($("orientation").value);
  p.sky_model = $("sky").value;
  p.turbidity = Number($("turbidity").value);
  p.aerosol = $("aerosol").value || null;
  const optional = (id) => ($(id).value.trim() === "" ? null : Number($(id).value));
  p.aerosol_optical_depth = optional("aod");
  p.angstrom_exponent = optional("angstrom");
  p.sun = $("sun").checked;
  p.environment = $("panorama").value || null;
  p.environment_rotation_deg = Number($("panorama-rotation").value);
  p.holdout_ground = $("holdout").checked;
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
  $("aerosol").value = p.aerosol ?? "";
  $("aod").value = p.aerosol_optical_depth == null ? "" : String(p.aerosol_optical_depth);
  $("angstrom").value = p.angstrom_exponent == null ? "" : String(p.angstrom_exponent);
  $("sun").checked = p.sun;
  $("panorama").value = p.environment ?? "";
  $("panorama-rotation").value = String(p.environment_rotation_deg);
  $("holdout").checked = !!p.holdout_ground;
  aerosolControls();
}

/** The aerosol words are the atmosphere model's: the controls are off for the others. */
function aerosolControls() {
  for (const id of ["aerosol", "aod", "angstrom"]) $(id).disabled = $("sky").value !== "atmosphere";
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

/**
 * The HUD's sky dome, seen from above (zenith in the middle, the horizon the circle,
 * radius ∝ zenith angle), drawn in the scene's frame: the scene's −z up, so the compass
 * turns with the orientation (compass azimuth φ is at φ − orientation clockwise from up,
 * docs/conventions.md). The day's sun path (SPA, from the server), the sun now (yellow),
 * the panorama's sun when one was found (orange ring), and the camera's view (a wedge).
 */
function drawDome() {
  const dome = $("dome");
  const g = dome.getContext("2d");
  const [w, h] = [dome.width, dome.height];
  const [cx, cy, radius] = [w / 2, h / 2, w / 2 - 14];
  const p = state.params;
  g.clearRect(0, 0, w, h);
  if (!p) return;
  const orientation = p.orientation_deg;
  const at = (elevation, azimuth) => {
    const r = (radius * (90 - elevation)) / 90;
    const psi = ((azimuth - orientation) * Math.PI) / 180;
    return [cx + r * Math.sin(psi), cy - r * Math.cos(psi)];
  };
  g.fillStyle = "rgba(40, 70, 120, 0.6)";
  g.strokeStyle = "#ccc";
  g.lineWidth = 1;
  g.beginPath();
  g.arc(cx, cy, radius, 0, 2 * Math.PI);
  g.fill();
  g.stroke();
  g.strokeStyle = "rgba(255,255,255,0.25)";
  for (const el of [30, 60]) {
    g.beginPath();
    g.arc(cx, cy, (radius * (90 - el)) / 90, 0, 2 * Math.PI);
    g.stroke();
  }
  g.fillStyle = "#eee";
  g.font = "11px system-ui, sans-serif";
  g.textAlign = "center";
  g.textBaseline = "middle";
  for (const [name, azimuth] of [["N", 0], ["E", 90], ["S", 180], ["W", 270]]) {
    const psi = ((azimuth - orientation) * Math.PI) / 180;
    g.fillText(name, cx + (radius + 8) * Math.sin(psi), cy - (radius + 8) * Math.cos(psi));
  }
  // The camera: the view direction (scene frame: the camera sits at azimuth az around +y,
  // 0 on +z, and looks back through the target, at −az clockwise from −z).
  const view = (-p.camera.azimuth_deg * Math.PI) / 180;
  g.fillStyle = "rgba(255,255,255,0.18)";
  g.beginPath();
  g.moveTo(cx, cy);
  g.arc(cx, cy, radius, view - Math.PI / 2 - 0.35, view - Math.PI / 2 + 0.35);
  g.closePath();
  g.fill();
  const path = state.sunPath;
  state.domeDrawn = (state.domeDrawn ?? 0) + 1;
  if (!path) return;
  g.strokeStyle = "#f5c542";
  g.lineWidth = 1.5;
  g.beginPath();
  let pen = false;
  for (const [, elevation, azimuth] of path.points) {
    if (elevation < 0) { pen = false; continue; }
    const [x, y] = at(elevation, azimuth);
    if (pen) g.lineTo(x, y); else g.moveTo(x, y);
    pen = true;
  }
  g.stroke();
  if (path.sun && path.sun[0] > -1) {
    const [x, y] = at(Math.max(0, path.sun[0]), path.sun[1]);
    g.fillStyle = path.sun[0] > 0 ? "#ffe14d" : "#a08020";
    g.beginPath();
    g.arc(x, y, 5, 0, 2 * Math.PI);
    g.fill();
  }
  const found = state.panoramaSun;
  if (found && p.environment) {
    const [x, y] = at(Math.max(0, found.elevation_deg), found.azimuth_deg);
    g.strokeStyle = "#ff8c1a";
    g.lineWidth = 2;
    g.beginPath();
    g.arc(x, y, 7, 0, 2 * Math.PI);
    g.stroke();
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
      for (const name of message.aerosols) $("aerosol").append(new Option(name, name));
      for (const name of message.operators.filter((o) => o in OPERATORS)) $("operator").append(new Option(name, name));
      startToneMapping(message.tonemap);
      operatorControls();
      for (const [name, lat, lon, offset] of PLACES) $("place").append(new Option(name, JSON.stringify([lat, lon, offset])));
      $("place").prepend(new Option("(the scene's place)", ""));
      $("place").value = "";
      markDay(message.sun_times);
      state.sunPath = message.sun_path;
      writeControls();
      drawDome();
      $("status").textContent = `${message.scene}: rendering`;
      send({ type: "list_panoramas" });
      changed();
      break;
    }
    case "sun_times":
      if (message.generation === state.generation) {
        markDay(message.sun_times);
        state.sunPath = message.sun_path;
        drawDome();
      }
      break;
    case "hud":
      onHud(message);
      break;
    case "scene_sun":
      if (message.generation !== state.generation) break;
      // The sun heliodon-envmap found in the panorama: it lights the scene as its sun
      // (with "Sun" on), so the HUD and the dome show it.
      state.panoramaSun = message.from === "environment" && message.found ? message : null;
      $("hud-panorama").hidden = message.from !== "environment";
      $("hud-panorama-sun").textContent = state.panoramaSun
        ? `elevation ${message.elevation_deg.toFixed(1)}°, azimuth ${message.azimuth_deg.toFixed(1)}°${state.params.sun ? " (the scene's sun)" : ""}`
        : "none found";
      drawDome();
      break;
    case "panoramas":
      for (const file of message.files) $("panorama").append(new Option(file, file));
      if (state.params?.environment) $("panorama").value = state.params.environment;
      break;
    case "day_started":
      state.day = { ...message, done: 0 };
      $("day-progress").max = message.total;
      $("day-progress").value = 0;
      $("day-status").textContent = `rendering ${message.frames} frames into ${message.folder}/`;
      break;
    case "day_progress":
      $("day-progress").value = message.done;
      if (state.day) state.day.done = message.done;
      break;
    case "day_done": {
      state.day = { ...state.day, ...message, finished: true };
      $("render-day").disabled = false;
      $("cancel-day").disabled = true;
      $("day-status").textContent = `wrote ${message.file}`;
      const video = $("day-video");
      video.src = `/video/${message.video}.mp4?token=${encodeURIComponent(token)}`;
      video.hidden = false;
      video.play().catch(() => {});
      break;
    }
    case "day_cancelled":
      state.day = { ...state.day, cancelled: true };
      $("render-day").disabled = false;
      $("cancel-day").disabled = true;
      $("day-status").textContent = "cancelled";
      break;
    case "saved":
      state.saved.push(message);
      $("saved").textContent = `saved ${message.file} (${message.spp} spp)`;
      break;
    case "error":
      if (message.message.startsWith("render day")) {
        $("render-day").disabled = false;
        $("cancel-day").disabled = true;
        $("day-status").textContent = message.message;
      }
      state.errors.push(message.message);
      $("status").textContent = `error: ${message.message}`;
      break;
  }
});
socket.addEventListener("close", (event) => {
  $("status").textContent = `disconnected${event.reason ? `: ${event.reason}` : ""}`;
});

for (const id of ["date", "time", "lat", "lon", "orientation", "sky", "turbidity", "aerosol", "aod", "angstrom", "sun", "panorama", "panorama-rotation", "holdout"]) {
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
for (const id of ["exposure", "gamma"]) $(id).addEventListener("input", draw);
$("operator").addEventListener("input", () => { operatorControls(); draw(); });

function save(what) {
  const d = display();
  send({ type: "save", what, operator: d.operator, params: d.params, exposure_ev: d.exposureEv, gamma18: d.gamma18 });
}
$("save-exr").addEventListener("click", () => save("exr"));
$("save-png").addEventListener("click", () => save("png"));
$("save-scene").addEventListener("click", () => save("scene"));
$("render-day").addEventListener("click", () => {
  state.day = null;
  $("render-day").disabled = true;
  $("cancel-day").disabled = false;
  $("day-status").textContent = "starting…";
  send({ type: "render_day", width: Number($("day-width").value), frames: Number($("day-frames").value), spp: Number($("day-spp").value) });
});
$("cancel-day").addEventListener("click", () => send({ type: "cancel_day" }));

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

// Mouse: drag to orbit the camera around its target, right- or shift-drag to pan the
// target in the view plane, wheel to zoom.
let drag = null;
canvas.addEventListener("contextmenu", (event) => event.preventDefault());
canvas.addEventListener("pointerdown", (event) => {
  drag = { x: event.clientX, y: event.clientY, pan: event.button === 2 || event.shiftKey };
  canvas.setPointerCapture(event.pointerId);
});
canvas.addEventListener("pointermove", (event) => {
  if (!drag || !state.params) return;
  const c = state.params.camera;
  const [dx, dy] = [event.clientX - drag.x, event.clientY - drag.y];
  if (drag.pan) {
    // The view plane's right and up vectors; the image follows the pointer.
    const [az, el] = [(c.azimuth_deg * Math.PI) / 180, (c.elevation_deg * Math.PI) / 180];
    const f = [-Math.cos(el) * Math.sin(az), -Math.sin(el), -Math.cos(el) * Math.cos(az)];
    const right = [-f[2], 0, f[0]];
    const norm = Math.hypot(...right) || 1;
    const r = right.map((v) => v / norm);
    const up = [r[1] * f[2] - r[2] * f[1], r[2] * f[0] - r[0] * f[2], r[0] * f[1] - r[1] * f[0]];
    const scale = (1.5 * c.distance) / canvas.getBoundingClientRect().height;
    const pan = c.pan ?? [0, 0, 0];
    c.pan = pan.map((v, i) => Math.min(1e4, Math.max(-1e4, v - scale * dx * r[i] + scale * dy * up[i])));
  } else {
    c.azimuth_deg = ((c.azimuth_deg - 0.4 * dx + 540) % 360) - 180;
    c.elevation_deg = Math.min(89, Math.max(-10, c.elevation_deg + 0.3 * dy));
  }
  drag = { ...drag, x: event.clientX, y: event.clientY };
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
