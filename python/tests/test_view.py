"""The interactive page (issue 22) in a real browser: `graspmap view`'s page opened by
Debian's Chromium (WebGL 2 through SwiftShader), driven by Playwright, with every request
but the page's own blocked. Colours are read off screenshots and compared with the
colormap's colour of the value the test computes from map.csv itself."""

import csv
import io
import json
import os
import pathlib
import subprocess
import time

import numpy as np
import pytest

import graspmap

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(os.environ.get("GRASPMAP_BIN", ROOT / "target" / "release" / "graspmap"))
CHROMIUM = os.environ.get("GRASPMAP_CHROMIUM", "/usr/bin/chromium")
FLAGS = ["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--no-sandbox"]
VIEWPORT = {"width": 1100, "height": 760}


def missing(what):
    if os.environ.get("GRASPMAP_REQUIRE_BROWSER") == "1":
        pytest.fail(f"{what} is missing and GRASPMAP_REQUIRE_BROWSER=1")
    pytest.skip(f"{what} is missing: the browser tests are skipped")


@pytest.fixture(scope="module")
def browser():
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        missing("playwright (pip)")
    if not os.path.exists(CHROMIUM):
        missing(f"Chromium ({CHROMIUM})")
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        yield b
        b.close()


def run(*args):
    subprocess.run([BIN, "-q", *map(str, args)], check=True)


def read_csv(dir):
    with open(dir / "map.csv", newline="") as f:
        r = csv.reader(f)
        header = next(r)
        return header, list(r)


class Opened:
    """A page loaded with the network blocked: its console errors and the requests tried."""

    def __init__(self, browser, path):
        self.page = browser.new_page(viewport=VIEWPORT, device_scale_factor=1)
        self.errors, self.requests = [], []
        self.page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else None)
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        url = pathlib.Path(path).resolve().as_uri()

        def route(r):
            self.requests.append(r.request.url)
            if r.request.url == url:
                r.continue_()
            else:
                r.abort()

        self.page.route("**/*", route)
        self.page.goto(url)
        # The page's CSP forbids eval, so the test polls rather than waiting on a predicate.
        deadline = time.time() + 60
        while not self.page.evaluate("window.viewer !== undefined || document.getElementById('error').textContent !== ''"):
            assert time.time() < deadline, "the page did not start"
            time.sleep(0.05)
        assert self.page.evaluate("document.getElementById('error').textContent") == ""

    def screenshot(self):
        from PIL import Image

        self.page.evaluate("window.viewer.render()")
        return np.asarray(Image.open(io.BytesIO(self.page.screenshot())).convert("RGB")).astype(int)

    def project(self, point):
        """The viewport pixel where the page's camera draws `point`."""
        return self.page.evaluate(
            """([x, y, z]) => { const v = window.viewer; const p = new v.THREE.Vector3(x, y, z).project(v.camera);
                 const r = v.renderer.domElement.getBoundingClientRect();
                 return [r.left + (p.x + 1) / 2 * r.width, r.top + (1 - p.y) / 2 * r.height]; }""",
            list(map(float, point)),
        )

    def close(self):
        self.page.close()


@pytest.fixture(scope="module")
def apple(tmp_path_factory):
    """The default map of the generated apple and its page."""
    d = tmp_path_factory.mktemp("apple")
    run("gen", "apple", "--out", d / "apple.ply")
    run("map", d / "apple.ply", "--no-render", "--out", d / "m")
    run("view", d / "m", "--measure", "q_fsp", "--out", d / "map.html")
    return d


def per_direction(header, rows, measure):
    """Each direction's best ok roll (the first of equals) and its value, from map.csv."""
    col = {h: i for i, h in enumerate(header)}
    best = {}
    for i, r in enumerate(rows):
        if r[col["status"]] != "ok":
            continue
        d, v = int(r[col["dir"]]), float(r[col[measure]])
        if d not in best or v > best[d][1]:
            best[d] = (i, v)
    return best


def test_the_page_loads_offline_without_errors_and_draws(browser, apple):
    page = apple / "map.html"
    # The default map's page is under 5 MB.
    assert page.stat().st_size < 5_000_000
    o = Opened(browser, page)
    assert o.errors == []
    assert o.requests == [page.resolve().as_uri()]
    shot = o.screenshot()
    canvas = shot[:, : VIEWPORT["width"] - 340]
    colours = np.unique(canvas.reshape(-1, 3), axis=0)
    assert len(colours) > 50, "the canvas is blank"
    o.close()


def test_the_pixel_of_a_direction_has_its_values_colour_and_clicking_lists_its_row(browser, apple):
    header, rows = read_csv(apple / "m")
    col = {h: i for i, h in enumerate(header)}
    info = json.loads((apple / "m" / "map.json").read_text())
    com = np.array(info["com"])
    first = {}
    for r in rows:
        first.setdefault(int(r[col["dir"]]), np.array([float(r[col[k]]) for k in ("px", "py", "pz")]))
    dirs = sorted(first)
    origin = np.array([first[d] for d in dirs])
    radius = np.linalg.norm(origin - com, axis=1).mean()
    unit = (origin - com) / np.linalg.norm(origin - com, axis=1)[:, None]
    a, b = per_direction(header, rows, "q_fsp"), per_direction(header, rows, "mu_min")
    o = Opened(browser, apple / "map.html")
    eye = np.array(o.page.evaluate("window.viewer.camera.position.toArray()")) - com
    eye /= np.linalg.norm(eye)
    # A direction facing the camera whose 8 neighbours have nearly its values in both
    # measures, so that the field's blend there is the direction's own value.
    near = np.argsort(-(unit @ unit.T), axis=1)[:, 1:9]

    def spread(best, g):
        return max(abs(best[dirs[n]][1] - best[dirs[g]][1]) for n in near[g])

    facing = [g for g in range(len(dirs)) if unit[g] @ eye > 0.85]
    g = min(facing, key=lambda g: max(spread(a, g), spread(b, g)))
    delta = max(spread(a, g), spread(b, g)) + 0.01
    assert delta < 0.05
    x, y = o.project(com + radius * unit[g])
    x, y = int(x), int(y)

    def colour_of(value, lut):
        """The colormap colours of the values within `delta` of `value`."""
        lo, hi = max(0.0, value - delta), min(1.0, value + delta)
        return lut[int(lo * 255 + 0.5): int(hi * 255 + 0.5) + 1]

    lut = graspmap.colormap("viridis")
    tolerance = 3  # 8-bit rounding of the vertex colours' interpolation

    def matches(pixel, value):
        return np.abs(colour_of(value, lut) - pixel).max(axis=1).min() <= tolerance

    pixel = o.screenshot()[y, x]
    va, vb = a[dirs[g]][1], b[dirs[g]][1]
    assert matches(pixel, va), (pixel, va)
    assert not matches(pixel, vb), "the two measures' colours must differ for the test to tell"
    o.page.select_option("#measure", "mu_min")
    pixel = o.screenshot()[y, x]
    assert matches(pixel, vb), (pixel, vb)
    assert not matches(pixel, va)
    # Clicking there lists the row of the best roll of that direction (by mu_min now).
    o.page.mouse.click(x + 0.5, y + 0.5)
    o.page.evaluate("window.viewer.render()")
    cells = o.page.eval_on_selector_all("#row td[data-column]", "tds => tds.map(t => [t.dataset.column, t.textContent])")
    row = rows[b[dirs[g]][0]]
    assert dict(cells) == dict(zip(header, row))
    assert dict(cells)["pose"] == str(b[dirs[g]][0])
    # The best list: mu_min's ten best ok poses (ties by pose), each value as map.csv has it.
    ok = [i for i, r in enumerate(rows) if r[col["status"]] == "ok"]
    ranked = sorted(ok, key=lambda i: (-float(rows[i][col["mu_min"]]), i))[:10]
    listed = o.page.eval_on_selector_all("#best li", "xs => xs.map(x => x.textContent)")
    assert listed == [f"pose {i}: mu_min {rows[i][col['mu_min']]}" for i in ranked]
    assert o.errors == []
    o.close()


def test_the_page_of_a_single_view_counts_its_statuses_as_map_json(browser, tmp_path):
    run("gen", "apple", "--points", "3000", "--out", tmp_path / "apple.ply")
    run("map", tmp_path / "apple.ply", "--camera", "0,-0.4,0.2", "--directions", "400", "--rolls", "8",
        "--no-render", "--out", tmp_path / "m")
    run("view", tmp_path / "m", "--out", tmp_path / "v.html", "--cut")
    counts = json.loads((tmp_path / "m" / "map.json").read_text())["summary"]["counts"]
    assert counts["occluded"] > 0
    o = Opened(browser, tmp_path / "v.html")
    shown = dict(
        t.split(" ")
        for t in o.page.eval_on_selector_all(".count", "xs => xs.map(x => x.textContent)")
    )
    assert {k: int(v) for k, v in shown.items()} == counts
    assert o.page.is_checked("#cut")
    assert "occluded" in o.page.text_content("#title")
    # Showing the occluded poses draws their markers.
    before = o.screenshot()
    o.page.check("input[data-status=occluded]")
    assert (o.screenshot() != before).any()
    assert o.errors == []
    o.close()


def test_names_that_look_like_markup_are_shown_as_text_and_run_nothing(browser, tmp_path):
    # The path closes a script element and opens one; the name (the file's stem) is markup
    # with quotes that would run script if it were ever parsed as HTML.
    stem = "\"'<img src=x onerror=\"window.__pwned=2\">c"
    cloud = tmp_path / "a\"b'</script><script>window.__pwned=1</script>" / f"{stem}.ply"
    cloud.parent.mkdir(parents=True)
    run("gen", "apple", "--points", "2000", "--out", cloud)
    run("map", cloud, "--directions", "200", "--rolls", "4", "--no-render", "--out", tmp_path / "m")
    run("view", tmp_path / "m", "--out", tmp_path / "x.html")
    o = Opened(browser, tmp_path / "x.html")
    assert o.page.evaluate("window.__pwned") is None
    assert o.page.text_content("#cloud") == f"cloud: {cloud}"
    assert o.page.text_content("#title") == stem
    assert o.page.title() == f"{stem} - graspmap"
    assert o.errors == []
    o.close()


def test_map_to_html_is_the_pages_content_and_show_opens_it(tmp_path, monkeypatch):
    run("gen", "apple", "--points", "2000", "--out", tmp_path / "apple.ply")
    run("map", tmp_path / "apple.ply", "--directions", "200", "--rolls", "4", "--no-render",
        "--out", tmp_path / "m")
    run("view", tmp_path / "m", "--measure", "pao", "--out", tmp_path / "cli.html")
    monkeypatch.chdir(tmp_path)
    m = graspmap.load_map(tmp_path / "m")
    m.to_html(tmp_path / "py.html", measure="pao")

    def meta(path):
        text = path.read_text()
        start = text.index('id="meta">') + len('id="meta">')
        data = json.loads(text[start: text.index("</script>", start)])
        data.pop("source")
        return data, text[text.index('id="data">'):]

    assert meta(tmp_path / "py.html") == meta(tmp_path / "cli.html")
    with pytest.raises(TypeError, match="the page's options"):
        m.to_html(tmp_path / "bad.html", size="10,10")
    with pytest.raises(ValueError, match="measure"):
        m.to_html(tmp_path / "bad.html", measure="nope")
    opened = []
    monkeypatch.setattr("webbrowser.open", lambda url: opened.append(url))
    path = m.show(measure="pao")
    assert opened == [pathlib.Path(path).as_uri()]
    assert meta(pathlib.Path(path)) == meta(tmp_path / "cli.html")
    # graspmap.map(..., html=) writes the page of the map it returns.
    made = graspmap.map(tmp_path / "apple.ply", directions=200, rolls=4, html=tmp_path / "made.html")
    assert made.rows == 800 and (tmp_path / "made.html").stat().st_size > 100_000


def test_show_in_a_notebook_displays_the_page_inline(tmp_path, monkeypatch):
    import html
    import sys
    import types

    run("gen", "apple", "--points", "2000", "--out", tmp_path / "apple.ply")
    run("map", tmp_path / "apple.ply", "--directions", "200", "--rolls", "4", "--no-render",
        "--out", tmp_path / "m")
    monkeypatch.chdir(tmp_path)
    m = graspmap.load_map(tmp_path / "m")
    m.to_html(tmp_path / "page.html")
    # A stand-in IPython kernel: get_ipython() with an IPKernelApp config, and display().
    shown = []
    ipython = types.ModuleType("IPython")
    ipython.get_ipython = lambda: types.SimpleNamespace(config={"IPKernelApp": {}})
    display = types.ModuleType("IPython.display")
    display.HTML = lambda text: ("HTML", text)
    display.display = shown.append
    monkeypatch.setitem(sys.modules, "IPython", ipython)
    monkeypatch.setitem(sys.modules, "IPython.display", display)
    monkeypatch.setattr("webbrowser.open", lambda url: pytest.fail("a notebook opens no browser"))
    assert m.show() is None
    [(kind, frame)] = shown
    assert kind == "HTML" and frame.startswith('<iframe ') and frame.endswith("></iframe>")
    srcdoc = frame[frame.index('srcdoc="') + len('srcdoc="'): frame.rindex('"')]
    assert '"' not in srcdoc and html.unescape(srcdoc) == (tmp_path / "page.html").read_text()


def test_the_plan_page_loads_offline_and_a_clicked_grasp_shows_its_plan_csv_row(browser, tmp_path):
    from test_plan import scene

    view = scene(tmp_path)
    run("plan", view, "--camera", "file", "--backend", "cpu", "--no-render", "--out", tmp_path / "p")
    page = tmp_path / "plan.html"
    run("view", tmp_path / "p", "--out", page)
    with open(tmp_path / "p" / "plan.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    o = Opened(browser, page)
    assert o.errors == []
    assert o.requests == [page.resolve().as_uri()]
    shot = o.screenshot()
    # Flat colours: the table's grey, the objects', the grasps' and their outlines.
    assert len(np.unique(shot[:, : VIEWPORT["width"] - 340].reshape(-1, 3), axis=0)) > 8, "the canvas is blank"
    # One list entry per grasp, best first; clicking the third shows its row.
    items = o.page.locator("#grasps li")
    assert items.count() == len(rows) == 5
    items.nth(2).click()
    assert o.page.evaluate("window.viewer.selected()") == 2
    shown = {e.get_attribute("data-column"): e.inner_text() for e in o.page.locator("#row td[data-column]").all()}
    assert shown["rank"] == rows[2]["rank"] and shown["pose"] == rows[2]["pose"]
    assert float(shown["px"]) == pytest.approx(float(rows[2]["px"]), abs=1e-6)
    # A click on a grasp's palm in the scene selects that grasp.
    for g in range(5):
        x, y = o.page.evaluate(f"window.viewer.graspPixel({g})")
        o.page.mouse.click(x, y)
        if o.page.evaluate("window.viewer.selected()") == g:
            break
    else:
        pytest.fail("no grasp was selected by clicking its palm")
    o.close()
