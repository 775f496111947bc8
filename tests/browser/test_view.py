"""End-to-end test of `heliodon view` in a real browser: headless Chromium (Debian's
`chromium`) driven by Playwright's Python package.

It starts `heliodon view` on port 0, reads the URL from the first line of stdout, loads the
page, waits for an image, drags "Time of day" from noon towards sunset and checks that the
image changes and the shadow moves the right way (East, to the right of a camera looking
North), presses `*` and checks the displayed pixels change while rendering does not restart,
and saves the scene and checks that `heliodon render` of it reproduces the view.

Environment: HELIODON_BIN (default target/debug/heliodon), CHROMIUM (default
/usr/bin/chromium), HELIODON_VIEW_SCREENSHOTS (a folder: screenshots for docs/view.md).
"""

import json
import os
import pathlib
import struct
import subprocess
import tomllib
import zlib

import pytest
from playwright.sync_api import sync_playwright

ROOT = pathlib.Path(__file__).resolve().parents[2]
TARGET = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
BIN = pathlib.Path(os.environ.get("HELIODON_BIN", TARGET / "debug" / "heliodon"))
CHROMIUM = os.environ.get("CHROMIUM", "/usr/bin/chromium")
SHOTS = os.environ.get("HELIODON_VIEW_SCREENSHOTS")

# A grey ball on a green lawn at DTU Lyngby on the March equinox, the camera South of it
# looking North (East on the right), small so the test is quick.
SCENE = """
[camera]
position = [0.0, 1.4, 3.0]
look_at = [0.0, 0.25, 0.0]
fov_deg = 40

[film]
width = 160
height = 90
spp = 8
max_depth = 2
seed = 1
output = "ball.exr"

[tonemap]
operator = "reinhard2002"
params = { key = 0.25 }

[[shape]]
type = "plane"
size = [4000, 4000]
material = { type = "diffuse", reflectance = [0.08, 0.35, 0.06] }

[[shape]]
type = "sphere"
radius = 0.3
translate = [0.0, 0.3, 0.0]
material = { type = "diffuse", reflectance = [0.75, 0.72, 0.68] }

[sky]
model = "preetham"
turbidity = 3

[sun]
latitude_deg = 55.7858
longitude_deg = 12.5233
time = "2026-03-20T12:00:00+01:00"
"""

MAX_SPP = 16


def read_png_rgb(path):
    """The RGB bytes of an 8-bit RGB PNG (what `heliodon render` writes), without Pillow."""
    data = pathlib.Path(path).read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, width, height = 8, b"", 0, 0
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos : pos + 4])
        kind = data[pos + 4 : pos + 8]
        body = data[pos + 8 : pos + 8 + length]
        if kind == b"IHDR":
            width, height, depth, colour = struct.unpack(">IIBB", body[:10])
            assert (depth, colour) == (8, 2), "8-bit RGB"
        elif kind == b"IDAT":
            idat += body
        pos += 12 + length
    raw = zlib.decompress(idat)
    stride = 3 * width
    out = bytearray(height * stride)
    prev = bytearray(stride)
    for y in range(height):
        f = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1 : (y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - 3] if i >= 3 else 0
            b = prev[i]
            c = prev[i - 3] if i >= 3 else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                line[i] = (line[i] + pred) & 255
        out[y * stride : (y + 1) * stride] = line
        prev = line
    return width, height, bytes(out)


def canvas_rgb(page):
    """The canvas as shown: width, height, RGB bytes."""
    w, h, data = page.evaluate(
        """() => {
            const c = document.getElementById('image');
            const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
            const rgb = [];
            for (let i = 0; i < d.length; i += 4) rgb.push(d[i], d[i + 1], d[i + 2]);
            return [c.width, c.height, rgb];
        }"""
    )
    return w, h, bytes(data)


def mean_abs_diff(a, b):
    assert len(a) == len(b)
    return sum(abs(x - y) for x, y in zip(a, b)) / len(a)


def block_means(w, h, rgb, block=10):
    """Means of block × block tiles, per channel: noise averages out, the picture stays."""
    out = []
    for by in range(0, h - block + 1, block):
        for bx in range(0, w - block + 1, block):
            for c in range(3):
                s = 0
                for y in range(by, by + block):
                    row = 3 * (y * w + bx) + c
                    s += sum(rgb[row : row + 3 * block : 3])
                out.append(s / (block * block))
    return out


def shadow_centroid_x(w, h, rgb):
    """Mean x of the lawn's shadowed pixels (green, much darker than the lawn's median),
    relative to the image centre (the ball's), in pixels."""
    lawn = []
    for y in range(h // 3, h):
        for x in range(w):
            r, g, b = rgb[3 * (y * w + x) : 3 * (y * w + x) + 3]
            if g > 1.3 * r and g > 1.3 * b:
                lawn.append((x, g))
    assert len(lawn) > w, "the lawn is in view"
    median = sorted(g for _, g in lawn)[len(lawn) // 2]
    dark = [x for x, g in lawn if g < 0.6 * median]
    assert dark, "a shadow on the lawn"
    return sum(dark) / len(dark) - w / 2


def wait_converged(page, generation=None, after=None):
    """Waits until the page shows a full frame of MAX_SPP of its current view (of view
    `generation` if given; of a view newer than `after` if given: a control's change is sent
    up to 25 ms later, so right after one the old view still counts as current)."""
    page.wait_for_function(
        f"""() => {{
            const s = window.heliodon;
            return s.shownGeneration === s.generation && !s.preview && s.spp >= {MAX_SPP}
                {'' if generation is None else f'&& s.generation === {generation}'}
                {'' if after is None else f'&& s.generation > {after}'};
        }}""",
        timeout=120_000,
    )


@pytest.fixture()
def server(tmp_path):
    if not BIN.exists():
        pytest.fail(f"{BIN} is missing: build it with `cargo build -p heliodon-cli`")
    scene = tmp_path / "ball.toml"
    scene.write_text(SCENE)
    proc = subprocess.Popen(
        [str(BIN), "view", str(scene), "--port", "0", "--max-spp", str(MAX_SPP)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        url = proc.stdout.readline().strip()
        assert url.startswith("http://127.0.0.1:") and "/?token=" in url, url
        yield url, tmp_path
    finally:
        proc.terminate()
        proc.wait(timeout=10)


def screenshot(page, name, part=None):
    """The page's top (or the element `part`, a selector) for docs/view.md."""
    if SHOTS:
        pathlib.Path(SHOTS).mkdir(parents=True, exist_ok=True)
        path = str(pathlib.Path(SHOTS) / name)
        if part:
            page.locator(part).screenshot(path=path)
        else:
            page.evaluate("() => window.scrollTo(0, 0)")
            page.screenshot(path=path)


def test_view_in_a_browser(server):
    url, folder = server
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1180, "height": 760})
        page.goto(url)
        # Every control has a visible label (and so is scriptable by it).
        for label in ["Date", "Time of day", "Latitude", "Longitude", "Orientation",
                      "Sky model", "Turbidity", "Sun", "Exposure", "Tone mapping"]:
            assert page.get_by_label(label, exact=True).is_visible(), label
        wait_converged(page)
        # The page starts with the scene's own [tonemap]: Reinhard 2002 with key 0.25.
        assert page.get_by_label("Tone mapping", exact=True).input_value() == "reinhard2002"
        assert page.get_by_label("Key a", exact=True).input_value() == "0.25"
        w, h, noon = canvas_rgb(page)
        assert (w, h) == (160, 90)
        noon_shadow = shadow_centroid_x(w, h, noon)
        assert page.locator("#hud-spp").inner_text() == str(MAX_SPP)
        assert "°" in page.locator("#hud-elevation").inner_text()
        screenshot(page, "view-noon.png")

        # Drag "Time of day" from noon to 40 minutes before sunset.
        slider = page.get_by_label("Time of day", exact=True)
        box = slider.bounding_box()
        lo, hi = float(slider.get_attribute("min")), float(slider.get_attribute("max"))
        sunset = float(page.locator(".mark-sunset").get_attribute("data-minutes"))
        x_of = lambda minutes: box["x"] + box["width"] * (minutes - lo) / (hi - lo)
        generation = page.evaluate("window.heliodon.generation")
        page.mouse.move(x_of(float(slider.input_value())), box["y"] + box["height"] / 2)
        page.mouse.down()
        for step in range(1, 11):
            t = 720 + (sunset - 40 - 720) * step / 10
            page.mouse.move(x_of(t), box["y"] + box["height"] / 2)
        page.mouse.up()
        evening = float(slider.input_value())
        assert sunset - 60 < evening < sunset - 20, (evening, sunset)
        assert page.evaluate("window.heliodon.generation") > generation
        wait_converged(page)
        _, _, dusk = canvas_rgb(page)
        assert mean_abs_diff(noon, dusk) > 5, "the image changes"
        dusk_shadow = shadow_centroid_x(w, h, dusk)
        # The sun low in the West: the shadow falls East, to the right of the ball.
        assert dusk_shadow > noon_shadow + 10, (noon_shadow, dusk_shadow)
        screenshot(page, "view-evening.png")

        # '*': the lecture's γ 1.8 in the page; the render goes on.
        before = page.evaluate("[window.heliodon.generation, window.heliodon.spp, window.heliodon.frames]")
        page.locator("body").press("*")
        _, _, gamma = canvas_rgb(page)
        after = page.evaluate("[window.heliodon.generation, window.heliodon.spp, window.heliodon.frames]")
        assert mean_abs_diff(dusk, gamma) > 2, "the displayed pixels change"
        assert after[0] == before[0] and after[1] >= before[1], (before, after)
        assert page.get_by_label("Lecture γ 1.8 (*)").is_checked()
        screenshot(page, "view-evening-gamma18.png")
        page.locator("body").press("*")

        # Every tone-mapping operator, and a parameter of each, changes the displayed pixels
        # without restarting the render.
        before = page.evaluate("[window.heliodon.generation, window.heliodon.spp]")
        operator = page.get_by_label("Tone mapping", exact=True)
        names = operator.evaluate("(s) => Array.from(s.options).map((o) => o.value)")
        assert len(names) == 12, names
        _, _, previous = canvas_rgb(page)
        for name in names:
            if name == "reinhard2002":
                continue
            operator.select_option(name)
            _, _, mapped = canvas_rgb(page)
            assert mapped != previous, f"{name} changes the pixels"
            previous = mapped
            params = page.locator("#operator-params input[type=number]")
            if params.count():
                first = params.first
                low, high = float(first.get_attribute("min")), float(first.get_attribute("max"))
                default = float(first.input_value() or 1)
                # A value may leave a saturated image as it was (a small `fraction` of a range
                # whose top is the sun's radiance keeps every sky pixel white), so the first
                # in-range candidate that changes the pixels counts.
                changed = False
                for value in [default * 0.5, default + 1, (low + high) / 2]:
                    if value == default or not low < value <= high:
                        continue
                    first.fill(f"{value:g}")
                    _, _, tuned = canvas_rgb(page)
                    previous = tuned
                    if tuned != mapped:
                        changed = True
                        break
                assert changed, f"{name} {first.get_attribute('data-param')} changes the pixels"
        after = page.evaluate("[window.heliodon.generation, window.heliodon.spp]")
        assert after[0] == before[0] and after[1] >= before[1], (before, after)
        operator.select_option("reinhard2002")

        # Save the scene; `heliodon render` of it reproduces the view.
        _, _, shown = canvas_rgb(page)
        page.get_by_role("button", name="Save scene").click()
        # A function, not an expression: Playwright polls an expression through eval(), which
        # the page's Content-Security-Policy (no 'unsafe-eval') refuses.
        page.wait_for_function("() => window.heliodon.saved.length >= 1", timeout=30_000)
        saved = page.evaluate("window.heliodon.saved[0]")
        assert saved["spp"] == MAX_SPP
        browser.close()

    scene_file = folder / saved["file"]
    assert scene_file.is_file() and scene_file.parent == folder
    # "Save scene" writes the page's tone mapping back.
    tonemap = tomllib.loads(scene_file.read_text())["tonemap"]
    assert tonemap["operator"] == "reinhard2002" and tonemap["params"]["key"] > 0, tonemap
    report = subprocess.run(
        [str(BIN), "render", str(scene_file), "--json"],
        capture_output=True, text=True, check=True,
    )
    png = json.loads(report.stdout)["frames_rendered"][0]["output"]
    rw, rh, rendered = read_png_rgb(png)
    assert (rw, rh) == (w, h)
    # Another random stream at the same samples per pixel: the same picture within noise.
    shown_blocks, rendered_blocks = block_means(w, h, shown), block_means(w, h, rendered)
    diff = mean_abs_diff(shown_blocks, rendered_blocks)
    assert diff < 3.0, f"saved scene renders {diff:.2f} levels off the view (10 × 10 block means)"
    assert mean_abs_diff(shown_blocks, block_means(w, h, noon)) > 5, "…and not the noon view"


def write_pfm(path, w, h, rgb):
    """A little-endian PFM (rows stored bottom to top) of the RGB floats `rgb`, top row first."""
    rows = [rgb[3 * w * y : 3 * w * (y + 1)] for y in range(h)]
    body = b"".join(struct.pack(f"<{3 * w}f", *row) for row in reversed(rows))
    pathlib.Path(path).write_bytes(b"PF\n%d %d\n-1.0\n" % (w, h) + body)


def canvas_count(page, element_id, low, high):
    """How many pixels of canvas `element_id` have RGBA inside [low, high] per channel
    (no code is sent as text: the page's CSP forbids eval)."""
    return page.evaluate(
        """([id, low, high]) => {
            const c = document.getElementById(id);
            const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
            let n = 0;
            for (let i = 0; i < d.length; i += 4) {
                let inside = true;
                for (let k = 0; k < 4; k++) inside = inside && d[i + k] >= low[k] && d[i + k] <= high[k];
                if (inside) n++;
            }
            return n;
        }""",
        [element_id, low, high],
    )


def write_panorama(path):
    """A small latitude-longitude radiance panorama: a blue sky, a grey ground and a small
    bright sun 30° up (row 10 of 60 … rows 0–29 are the sky), W·m⁻²·sr⁻¹."""
    w, h = 96, 48
    rgb = []
    for y in range(h):
        for x in range(w):
            if y < h // 2:
                up = 1 - y / (h / 2)
                rgb += [0.25 + 0.1 * up, 0.4 + 0.15 * up, 0.9]
            else:
                rgb += [0.3, 0.28, 0.25]
    for y in (15, 16):
        for x in (60, 61):
            i = 3 * (y * w + x)
            rgb[i : i + 3] = [4.0e4, 3.8e4, 3.5e4]
    write_pfm(path, w, h, rgb)


def test_view_features(server):
    """Pan, the sky dome, the panorama's sun and the holdout ground, and Render day."""
    url, folder = server
    write_panorama(folder / "street.pfm")
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        page = browser.new_page(viewport={"width": 1180, "height": 900})
        page.goto(url)
        wait_converged(page)
        w, h, before = canvas_rgb(page)

        # The dome: the horizon, the compass and the day's sun path (yellow) are drawn.
        page.wait_for_function("() => window.heliodon.domeDrawn > 0 && window.heliodon.sunPath")
        assert canvas_count(page, "dome", [0, 0, 0, 1], [255, 255, 255, 255]) > 2000, "the dome is drawn"
        assert canvas_count(page, "dome", [200, 150, 0, 200], [255, 255, 120, 255]) > 20, "the sun path"

        # Shift-drag pans: the look-at moves in the view plane, the image moves.
        generation = page.evaluate("window.heliodon.generation")
        box = page.locator("#image").bounding_box()
        cx, cy = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
        page.keyboard.down("Shift")
        page.mouse.move(cx, cy)
        page.mouse.down()
        for k in range(1, 6):
            page.mouse.move(cx + 20 * k, cy)
        page.mouse.up()
        page.keyboard.up("Shift")
        pan = page.evaluate("window.heliodon.params.camera.pan")
        assert abs(pan[0]) + abs(pan[2]) > 0.1 and abs(pan[1]) < 1e-9, pan
        assert page.evaluate("window.heliodon.generation") > generation
        wait_converged(page)
        _, _, panned = canvas_rgb(page)
        assert mean_abs_diff(before, panned) > 3, "the pan moves the image"
        # The ball moved right with the pointer: its bright pixels' mean x grew.
        def ball_x(rgb):
            xs = [i % w for i in range(w * h) if min(rgb[3 * i : 3 * i + 3]) > 150]
            return sum(xs) / max(1, len(xs))
        assert ball_x(panned) > ball_x(before), (ball_x(before), ball_x(panned))

        # A panorama: the sun found in it shows in the HUD and on the dome.
        page.wait_for_function("() => document.querySelectorAll('#panorama option').length > 1")
        generation = page.evaluate("window.heliodon.generation")
        page.get_by_label("Panorama", exact=True).select_option("street.pfm")
        wait_converged(page, after=generation)
        page.wait_for_function("() => window.heliodon.panoramaSun !== null && window.heliodon.panoramaSun !== undefined")
        found = page.evaluate("window.heliodon.panoramaSun")
        assert 20 < found["elevation_deg"] < 40, found
        assert "elevation" in page.locator("#hud-panorama-sun").inner_text()
        assert canvas_count(page, "dome", [230, 110, 0, 200], [255, 170, 60, 255]) > 5, "the panorama's sun"
        _, _, lawn = canvas_rgb(page)

        # The holdout ground: the lawn gives way to the photograph's ground.
        generation = page.evaluate("window.heliodon.generation")
        page.get_by_label("Holdout ground", exact=True).check()
        wait_converged(page, after=generation)
        _, _, holdout = canvas_rgb(page)
        assert mean_abs_diff(lawn, holdout) > 3, "the holdout changes the image"
        screenshot(page, "view-panorama-holdout.png")
        page.get_by_label("Holdout ground", exact=True).uncheck()
        page.get_by_label("Panorama", exact=True).select_option("")

        # Render day with tiny frames: progress, then a video that plays in the page.
        page.get_by_label("Day frame width", exact=True).fill("32")
        page.get_by_label("Day frames", exact=True).fill("3")
        page.get_by_label("Day samples per pixel", exact=True).fill("1")
        page.get_by_role("button", name="Render day").click()
        page.wait_for_function("() => window.heliodon.day && window.heliodon.day.finished", timeout=180_000)
        day = page.evaluate("window.heliodon.day")
        assert (folder / day["file"]).is_file()
        page.wait_for_function(
            "() => { const v = document.getElementById('day-video'); return v.readyState >= 2 && v.videoWidth > 0; }",
            timeout=30_000,
        )
        assert page.evaluate("document.getElementById('day-progress').value") == day["total"]
        page.evaluate("() => document.getElementById('day-video').pause()")
        screenshot(page, "view-day.png", "fieldset:has(#day-video)")
        browser.close()


# Each operator at its defaults and with other parameters and exposures (the page's names).
TONE_CASES = [
    ("linear", {}, 0), ("linear", {"fraction": 0.3, "saturation": 0.8}, 1),
    ("linear-lower-0.1", {}, 0),
    ("scale-gamma", {"scale": 0.05, "gamma": 2.2}, 0), ("scale-gamma", {}, -1),
    ("exponential", {"scale": 0.5, "gamma": 1.8}, 1),
    ("ward1997", {}, 0), ("ward1997", {"ceiling": "linear", "bins": 50, "ld_max": 300}, 0),
    ("reinhard2002", {}, 1), ("reinhard2002", {"white": 5, "key": 0.3, "saturation": 0.7}, 0),
    ("reinhard2002-local", {}, 0), ("reinhard2002-local", {"phi": 4, "scales": 5, "epsilon": 0.1}, 1),
    ("reinhard-devlin2005", {}, 0),
    ("reinhard-devlin2005", {"intensity": 1, "contrast": 0.6, "adaptation": 0.5, "chromatic": 0.3}, 0),
    ("drago2003", {}, 0), ("drago2003", {"bias": 0.7, "gamma": 2.2}, 0),
    ("aces", {}, 0), ("aces", {"variant": "narkowicz"}, 1),
    ("pbr-neutral", {}, 0), ("pbr-neutral", {"start_compression": 0.6, "desaturation": 0.3}, 2),
    ("agx", {}, 0), ("agx", {}, 3),
]


def test_page_tone_mapping_matches_the_library(server):
    """The page's tone mapper (web/tonemap.js) against `heliodon tonemap` (heliodon-image's
    operators) on one fixed linear image: 7 decades of luminance, four colours, a black pixel;
    every 8-bit value within 1/255."""
    url, folder = server
    w, h = 24, 16
    rgb = []
    for i in range(w * h):
        l = 10 ** (-3 + 7 * i / (w * h - 1))
        tint = [(1, 1, 1), (1.5, 0.8, 0.3), (0.2, 0.6, 1.9), (0.9, 1.1, 0.7)][(i % w + i // w) % 4]
        rgb += [0.0, 0.0, 0.0] if i == 5 else [l * t for t in tint]
    linear = folder / "tone-input.pfm"
    write_pfm(linear, w, h, rgb)
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox"])
        page = browser.new_page()
        page.goto(url)
        page.wait_for_function("() => window.heliodon.params !== null", timeout=60_000)
        results = page.evaluate(
            """([data, w, h, cases]) => cases.map(([operator, params, exposureEv]) => {
                const s = window.heliodon;
                return [s.effective(operator, params, exposureEv, false),
                        s.toneMapValues(data, w, h, { operator, params, exposureEv })];
            })""",
            [rgb, w, h, TONE_CASES],
        )
        browser.close()
    assert len(results) == len(TONE_CASES)
    for (operator, params, ev), (effective, values) in zip(TONE_CASES, results):
        args = []
        for key, value in effective["params"].items():
            if value is not None:
                args += ["--param", f"{key}={value}"]
        out = folder / "tone-output.png"
        subprocess.run(
            [str(BIN), "tonemap", str(linear), "-o", str(out), "--operator", operator,
             "--exposure", str(effective["exposureEv"])] + args,
            check=True, capture_output=True,
        )
        _, _, library = read_png_rgb(out)
        page_bytes = [round(255 * min(max(v, 0.0), 1.0)) for v in values]
        worst = max(abs(a - b) for a, b in zip(library, page_bytes))
        assert worst <= 1, f"{operator} {params} EV {ev}: {worst}/255 off heliodon tonemap"
