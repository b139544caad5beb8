"""The interactive page's size and first frame (issue 22): the default map of the generated
apple (4096 directions × 16 rolls), its page by ``graspmap view``, opened by headless
Chromium (SwiftShader WebGL 2) through Playwright, over ``--loads`` fresh pages.

    python python/benches/page_speed.py [--loads 10] [--chromium /usr/bin/chromium]

First frame: the page's own ``performance.now()`` after its first ``render`` (milliseconds
from the start of navigation: reading, decoding and inflating the data, building the
scene, drawing). Also timed: ``graspmap view`` writing the page.
"""

import argparse
import os
import pathlib
import subprocess
import tempfile
import time

import numpy as np
from playwright.sync_api import sync_playwright

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = pathlib.Path(os.environ.get("GRASPMAP_BIN", ROOT / "target" / "release" / "graspmap"))
FLAGS = ["--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--no-sandbox"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--loads", type=int, default=10)
    ap.add_argument("--chromium", default="/usr/bin/chromium")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        d = pathlib.Path(d)
        subprocess.run([BIN, "-q", "gen", "apple", "--out", d / "apple.ply"], check=True)
        subprocess.run([BIN, "-q", "map", d / "apple.ply", "--no-render", "--out", d / "m"], check=True)
        writes = []
        for _ in range(3):
            t = time.perf_counter()
            subprocess.run([BIN, "-q", "view", d / "m", "--out", d / "map.html"], check=True)
            writes.append(time.perf_counter() - t)
        size = (d / "map.html").stat().st_size
        url = (d / "map.html").as_uri()
        firsts = []
        with sync_playwright() as p:
            b = p.chromium.launch(executable_path=a.chromium, args=FLAGS)
            for _ in range(a.loads):
                page = b.new_page(viewport={"width": 1280, "height": 800})
                page.route("**/*", lambda r: r.continue_() if r.request.url == url else r.abort())
                page.goto(url)
                while not page.evaluate("window.viewer !== undefined"):
                    time.sleep(0.01)
                firsts.append(page.evaluate("window.viewer.firstFrameMs"))
                page.close()
            b.close()
        print(f"page: {size / 1e6:.2f} MB; graspmap view: median {1e3 * np.median(writes):.0f} ms of 3")
        print(f"first frame over {a.loads} loads: median {np.median(firsts):.0f} ms, "
              f"max {np.max(firsts):.0f} ms (min {np.min(firsts):.0f})")


if __name__ == "__main__":
    main()
