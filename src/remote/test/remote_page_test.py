#!/usr/bin/python3
"""The web remote's page in a real browser: Debian's headless Chromium driven by chromedriver
through Selenium, against `voxwall view --remote` on its own Xvfb.

Loads the page with the token; drags on the picture (the view /api/state reports and the wall's
picture both change, and a second tab sees the change); pinches with two touch points (CDP
Input.dispatchTouchEvent: the zoom grows); takes a screenshot (not empty, and the bezels between
the tiles are where the wall's layout puts them, in the wall's bezel colour); picks a TF preset
and the slice method and resets the view through the page's controls; reads the tiles' labels
(a level-0 fallback is L0, not FALLBACK) in /api/state and on the page.

Usage: remote_page_test.py VOXWALL_EXE. Without Chromium, chromedriver or Selenium it says so and
fails (exit 1).
"""
import json
import os
import shutil
import signal
import socket
import struct
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request
import zlib

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..",
                                "tests", "support"))
from xvfb import start_xvfb  # noqa: E402

TOKEN = "browser-test-token-0123456789"
BEZEL = (58, 58, 62)  # display::WallMosaic's bezel colour
FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--no-first-run",
         "--disable-dev-shm-usage", "--window-size=900,700"]


def fail(message):
    print("FAIL: " + message, flush=True)
    sys.exit(1)


def check(cond, message):
    if not cond:
        fail(message)
    print("ok: " + message, flush=True)


def browser_tools():
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    driver = shutil.which("chromedriver")
    try:
        import selenium  # noqa: F401
    except ImportError:
        fail("python3-selenium is not installed (apt-get install python3-selenium)")
    if not chromium or not driver:
        fail("Chromium or chromedriver is not installed (apt-get install chromium chromium-driver)")
    return chromium, driver


def free_port():
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def api(port, path, data=None, token=TOKEN):
    req = urllib.request.Request("http://127.0.0.1:%d%s" % (port, path),
                                 data=None if data is None else json.dumps(data).encode())
    if token:
        req.add_header("Authorization", "Bearer " + token)
    with urllib.request.urlopen(req, timeout=10) as r:
        return r.read()


def state(port):
    return json.loads(api(port, "/api/state"))


def wait_state(port, pred, what, timeout=60):
    end = time.time() + timeout
    s = None
    while time.time() < end:
        try:
            s = state(port)
            if "view" in s and pred(s):
                return s
        except (urllib.error.URLError, ConnectionError, ValueError):
            pass
        time.sleep(0.1)
    fail("timed out waiting for " + what + ": " + json.dumps(s)[:400])


def read_png(data):
    """RGB(A) 8-bit, non-interlaced PNG (what Chromium's screenshots are) to rows of pixels."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, width, height, channels = 8, b"", 0, 0, 0
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        chunk = data[pos + 8:pos + 8 + n]
        pos += 12 + n
        if kind == b"IHDR":
            width, height, depth, colour = struct.unpack(">IIBB", chunk[:10])
            assert depth == 8 and colour in (2, 6), (depth, colour)
            channels = 3 if colour == 2 else 4
        elif kind == b"IDAT":
            idat += chunk
    raw = zlib.decompress(idat)
    stride = width * channels
    rows, prev = [], bytearray(stride)
    for y in range(height):
        f = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - channels] if i >= channels else 0
            b = prev[i]
            c = prev[i - channels] if i >= channels else 0
            if f == 1:
                line[i] = (line[i] + a) & 255
            elif f == 2:
                line[i] = (line[i] + b) & 255
            elif f == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif f == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                line[i] = (line[i] + (a if pa <= pb and pa <= pc else b if pb <= pc else c)) & 255
        rows.append(line)
        prev = line
    return width, height, channels, rows


# The current picture, decoded by the browser: mean grey per tile, in the order of state.tiles.
TILE_MEANS_JS = """
const done = arguments[arguments.length - 1];
fetch('/api/frame.jpg', {headers: {Authorization: 'Bearer ' + arguments[0]}})
  .then(r => r.blob()).then(b => createImageBitmap(b)).then(bmp => {
    const c = document.createElement('canvas'); c.width = bmp.width; c.height = bmp.height;
    const g = c.getContext('2d'); g.drawImage(bmp, 0, 0);
    const px = g.getImageData(0, 0, c.width, c.height).data;
    done(state.wall.tiles.map(t => {
      const [x, y, w, h] = t.rect; let sum = 0, n = 0;
      for (let j = Math.floor(y * c.height) + 2; j < (y + h) * c.height - 2; ++j)
        for (let i = Math.floor(x * c.width) + 2; i < (x + w) * c.width - 2; ++i) {
          const k = (j * c.width + i) * 4; sum += px[k] + px[k + 1] + px[k + 2]; n += 3;
        }
      return n ? sum / n : 0;
    }));
  }).catch(e => done('error: ' + e));
"""


def main():
    if len(sys.argv) != 2:
        fail("usage: remote_page_test.py VOXWALL_EXE")
    exe = sys.argv[1]
    chromium, chromedriver = browser_tools()
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By

    work = tempfile.mkdtemp(prefix="voxwall-browser-")
    xvfb, display = start_xvfb()
    if not display:
        fail("Xvfb did not start")
    env = dict(os.environ, DISPLAY=display, LP_NUM_THREADS="1")
    viewer = driver = None
    try:
        def run(*args):
            subprocess.run([exe, *args], check=True, env=env, stdout=subprocess.DEVNULL)
        run("synth", work + "/p.nii", "--dims", "32,32,32", "--kind", "shepp-logan",
            "--no-progress")
        run("convert", work + "/p.nii", work + "/p.store", "--depth", "2", "--levels", "2",
            "--no-progress")
        with open(work + "/wall.json", "w") as f:
            f.write("""{"format": "voxwall-wall", "name": "test-3x2",
  "layout": {"columns": 3, "rows": 2}, "resolution": {"width": 160, "height": 100},
  "dimensions": {"tile_width": 0.16, "tile_height": 0.1,
                 "tile_borders": {"left": 0.01, "right": 0.01, "top": 0.01, "bottom": 0.01}},
  "nodes": [{"host": "localhost", "tiles": [
    {"column": 0, "row": 0, "display": 0}, {"column": 1, "row": 0, "display": 1},
    {"column": 2, "row": 0, "display": 2}, {"column": 0, "row": 1, "display": 3},
    {"column": 1, "row": 1, "display": 4}, {"column": 2, "row": 1, "display": 5}]}]}""")
        with open(work + "/token", "w") as f:
            f.write(TOKEN + "\n")
        port = free_port()
        viewer = subprocess.Popen(
            [exe, "view", work + "/p.store", "--wall", work + "/wall.json", "--window-width",
             "480", "--refine-ms", "20", "--renderer", "cpu", "--frames", "1000000", "--remote",
             str(port), "--remote-token-file", work + "/token", "--log", work + "/log.jsonl"],
            env=env, stdout=open(work + "/view.out", "w"), stderr=subprocess.STDOUT)
        line, end = "", time.time() + 30
        while time.time() < end and not line.endswith("\n"):
            with open(work + "/view.out") as f:
                line = next((x for x in f if x.startswith("remote:")), "")
            time.sleep(0.1)
        check(line.startswith("remote: http://127.0.0.1:%d/?token=%s" % (port, TOKEN)),
              "voxwall prints the remote's address: " + line.strip())
        url = line.split(" ", 1)[1].strip()
        before = wait_state(port, lambda s: s["refined"], "the first refined wall")

        try:
            api(port, "/api/state", {"rotate": [0, 45, 0]}, token="wrong-token-0123456789")
            fail("a wrong token was accepted")
        except urllib.error.HTTPError as e:
            check(e.code == 401, "a wrong token gets 401")
        check(state(port)["view"] == before["view"], "... and changes nothing")

        opts = webdriver.ChromeOptions()
        opts.binary_location = chromium
        for a in FLAGS + ["--user-data-dir=" + work + "/chromium"]:
            opts.add_argument(a)
        driver = webdriver.Chrome(service=Service(chromedriver), options=opts)
        driver.set_script_timeout(30)
        driver.get(url)
        end = time.time() + 30
        while time.time() < end and not driver.execute_script(
                "return typeof state !== 'undefined' && !!state && !!picture"):
            time.sleep(0.1)
        check(driver.execute_script("return !!picture"), "the page shows the wall's picture")
        means0 = driver.execute_async_script(TILE_MEANS_JS, TOKEN)
        check(isinstance(means0, list) and len(means0) == 6, "six tiles: %s" % means0)

        # A second browser tab: it must see what the first one does.
        first = driver.current_window_handle
        driver.switch_to.new_window("tab")
        driver.get(url)
        second = driver.current_window_handle
        driver.switch_to.window(first)

        # Drag on the picture: the trackball turns the volume.
        canvas = driver.find_element(By.ID, "wall")
        actions = ActionChains(driver)
        actions.move_to_element(canvas).click_and_hold()
        for _ in range(8):
            actions.move_by_offset(15, 0)
        actions.release().perform()
        moved = wait_state(port, lambda s: s["view"]["rotate"] != before["view"]["rotate"] and
                           s["refined"] and s["applied"] > 0, "the dragged view to refine")
        check(abs(moved["view"]["rotate"][1] - before["view"]["rotate"][1]) > 5,
              "the drag rotated the view about y: %s" % moved["view"]["rotate"])
        time.sleep(0.5)  # the refined picture is published within 100 ms
        means1 = driver.execute_async_script(TILE_MEANS_JS, TOKEN)
        diff = max(abs(a - b) for a, b in zip(means0, means1))
        check(diff > 1, "a tile of the wall's picture changed (mean grey by %.1f)" % diff)
        driver.switch_to.window(second)
        end = time.time() + 20
        while time.time() < end and driver.execute_script(
                "return state.view.rotate") != moved["view"]["rotate"]:
            time.sleep(0.1)
        check(driver.execute_script("return state.view.rotate") == moved["view"]["rotate"],
              "the second tab sees the new view")
        driver.switch_to.window(first)

        # The screenshot (of the dragged view): not empty; the bezels where the layout puts them.
        r = driver.execute_script("const r = document.getElementById('wall')"
                                  ".getBoundingClientRect(); return [r.left, r.top, r.width,"
                                  " r.height];")
        png = driver.get_screenshot_as_png()
        check(len(png) > 1000, "a screenshot of %d bytes" % len(png))
        width, height, channels, rows = read_png(png)
        dpr = driver.execute_script("return window.devicePixelRatio")
        tiles = moved["wall"]["tiles"]
        t0, t1 = tiles[0]["rect"], tiles[1]["rect"]
        # Between tile (0,0) and (1,0), half-way down the first row: bezel.
        bx = r[0] + r[2] * (t0[0] + t0[2] + t1[0]) / 2
        by = r[1] + r[3] * (t0[1] + t0[3] / 2)
        px = rows[int(by * dpr)][int(bx * dpr) * channels:int(bx * dpr) * channels + 3]
        check(max(abs(a - b) for a, b in zip(px, BEZEL)) <= 12,
              "the bezel between the first two tiles is the bezel colour: %s" % list(px))
        # Tile (0,0)'s middle: the black background around the volume.
        inside = r[1] + r[3] * (t0[1] + t0[3] * 0.5)
        ix = r[0] + r[2] * (t0[0] + t0[2] * 0.5)
        pi = rows[int(inside * dpr)][int(ix * dpr) * channels:int(ix * dpr) * channels + 3]
        check(max(abs(a - b) for a, b in zip(pi, BEZEL)) > 12,
              "inside a tile is not: %s" % list(pi))
        with open(os.environ.get("VOXWALL_BROWSER_SCREENSHOT", work + "/page.png"), "wb") as f:
            f.write(png)
        # Pinch: two touch points move apart.
        r = driver.execute_script("const r = document.getElementById('wall')"
                                  ".getBoundingClientRect(); return [r.left, r.top, r.width,"
                                  " r.height];")
        cx, cy = r[0] + r[2] / 2, r[1] + r[3] / 2
        zoom0 = state(port)["view"]["zoom"]

        def touch(kind, spread):
            pts = [] if kind == "touchEnd" else [
                {"x": cx - spread, "y": cy, "id": 1}, {"x": cx + spread, "y": cy, "id": 2}]
            driver.execute_cdp_cmd("Input.dispatchTouchEvent", {"type": kind, "touchPoints": pts})
        touch("touchStart", 20)
        for k in range(1, 9):
            touch("touchMove", 20 + 10 * k)
        touch("touchEnd", 0)
        pinched = wait_state(port, lambda s: s["view"]["zoom"] > zoom0 * 1.5 and s["refined"],
                             "the pinch to zoom in")
        check(True, "the pinch zoomed from %.3f to %.3f" % (zoom0, pinched["view"]["zoom"]))

        # The controls: a TF preset, the method, the view reset, each through the page.
        from selenium.webdriver.support.ui import Select
        other = next(n for n in pinched["tf"]["names"] if n != pinched["tf"]["name"])
        Select(driver.find_element(By.ID, "tf")).select_by_value(other)
        wait_state(port, lambda s: s["tf"]["name"] == other, "the TF preset " + other)
        Select(driver.find_element(By.ID, "method")).select_by_visible_text("slice")
        wait_state(port, lambda s: s["method"] == "slice", "the slice method")
        driver.find_element(By.ID, "reset").click()
        wait_state(port, lambda s: s["view"]["zoom"] == before["view"]["zoom"] and
                   s["view"]["rotate"] == before["view"]["rotate"], "the view reset")
        # Per tile, the HUD's label: a tile whose level is the finest it can have is never
        # FALLBACK (this store's fallback is level 0, the whole volume).
        s = wait_state(port, lambda s: s["refined"], "the reset view to refine")
        for t in s["tiles"]:
            check(t["label"] == ("NO DATA" if t["level"] is None else
                                 "FALLBACK" if t["fallback"] else "L%d" % t["level"]),
                  "tile label %s" % t)
            check(not (t["finest"] and t["label"] == "FALLBACK"), "a finest tile: %s" % t)
        check(any(t["label"] == "L0" and t["finest"] for t in s["tiles"]),
              "the level-0 fallback reads L0: %s" % s["tiles"])
        check(driver.execute_script("return state.tiles.map(t => t.label).join(',')") ==
              ",".join(t["label"] for t in s["tiles"]), "the page shows the same labels")

        print("PASS", flush=True)
    finally:
        if driver:
            driver.quit()
        if viewer:
            viewer.send_signal(signal.SIGTERM)
            try:
                viewer.wait(10)
            except subprocess.TimeoutExpired:
                viewer.kill()
        xvfb.terminate()
        xvfb.wait()
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main()
