#!/usr/bin/env python3
"""Loads an evaluation's report.html in headless Chromium and checks it.

Drives Chromium over the DevTools protocol on a pipe (--remote-debugging-pipe,
no network port): loads the page, collects console errors, uncaught exceptions
and failed loads, checks that every image decoded, screenshots each chart image
and fails when its area is blank (background only). Writes a screenshot of the
whole page when asked.

usage: check_report_html.py REPORT.html [--screenshot PNG] [--min-charts N]
exit: 0 ok, 1 a check failed, 77 Chromium is not installed (a skipped test).
"""
import argparse
import base64
import json
import os
import select
import shutil
import struct
import subprocess
import sys
import time
import zlib

SKIP = 77
# A chart area passes when at least this fraction of its pixels differs from
# the page background (white) and some of them are coloured: the data curves
# (axes, grid and labels are grey or black).
MIN_INK_FRACTION = 0.01
MIN_COLOURED_FRACTION = 0.0005
# The saved screenshot covers the page up to this height.
MAX_SCREENSHOT_HEIGHT = 16000


def decode_png(data):
    """(width, height, channels, rows of bytes) of an 8-bit RGB/RGBA PNG."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    pos, idat, width = 8, b"", None
    while pos < len(data):
        (length,) = struct.unpack(">I", data[pos:pos + 4])
        kind = data[pos + 4:pos + 8]
        body = data[pos + 8:pos + 8 + length]
        pos += 12 + length
        if kind == b"IHDR":
            width, height, depth, colour, _, _, interlace = struct.unpack(
                ">IIBBBBB", body)
            assert depth == 8 and colour in (2, 6) and interlace == 0, \
                "unsupported PNG layout"
            channels = 3 if colour == 2 else 4
        elif kind == b"IDAT":
            idat += body
    raw = zlib.decompress(idat)
    stride = width * channels
    rows, previous = [], bytearray(stride)
    for y in range(height):
        kind = raw[y * (stride + 1)]
        line = bytearray(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)])
        for i in range(stride):
            a = line[i - channels] if i >= channels else 0
            b = previous[i]
            c = previous[i - channels] if i >= channels else 0
            if kind == 1:
                line[i] = (line[i] + a) & 255
            elif kind == 2:
                line[i] = (line[i] + b) & 255
            elif kind == 3:
                line[i] = (line[i] + (a + b) // 2) & 255
            elif kind == 4:
                p = a + b - c
                pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                line[i] = (line[i] + pred) & 255
        rows.append(line)
        previous = line
    return width, height, channels, rows


def ink_fractions(png):
    """Fractions of the pixels that are not (near) white, and coloured."""
    width, height, channels, rows = decode_png(png)
    ink = coloured = 0
    for line in rows:
        for x in range(width):
            px = line[x * channels:x * channels + 3]
            if min(px) < 235:
                ink += 1
            if max(px) - min(px) > 60:
                coloured += 1
    n = float(width * height)
    return ink / n, coloured / n


class Browser:
    """Headless Chromium spoken to over --remote-debugging-pipe."""

    def __init__(self, chromium, width, height):
        to_browser_r, self.to_browser = os.pipe()
        self.from_browser, from_browser_w = os.pipe()

        def wire_pipes():
            a, b = os.dup(to_browser_r), os.dup(from_browser_w)
            os.dup2(a, 3)
            os.dup2(b, 4)

        self.proc = subprocess.Popen(
            [chromium, "--headless", "--no-sandbox", "--disable-gpu",
             "--remote-debugging-pipe", "--no-first-run",
             "--window-size=%d,%d" % (width, height), "about:blank"],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            close_fds=False, preexec_fn=wire_pipes)
        os.close(to_browser_r)
        os.close(from_browser_w)
        self.next_id, self.buffer, self.events = 1, b"", []

    def _read_message(self, deadline):
        while b"\0" not in self.buffer:
            left = deadline - time.time()
            if left <= 0 or not select.select([self.from_browser], [], [],
                                              left)[0]:
                raise TimeoutError("Chromium did not answer in time")
            chunk = os.read(self.from_browser, 1 << 20)
            if not chunk:
                raise RuntimeError("Chromium closed the pipe")
            self.buffer += chunk
        message, self.buffer = self.buffer.split(b"\0", 1)
        return json.loads(message)

    def call(self, method, params=None, session=None, timeout=60):
        request = {"id": self.next_id, "method": method,
                   "params": params or {}}
        if session:
            request["sessionId"] = session
        self.next_id += 1
        os.write(self.to_browser, json.dumps(request).encode() + b"\0")
        deadline = time.time() + timeout
        while True:
            message = self._read_message(deadline)
            if message.get("id") == request["id"]:
                if "error" in message:
                    raise RuntimeError("%s: %s" % (method, message["error"]))
                return message["result"]
            self.events.append(message)

    def wait_for(self, event, timeout=60):
        deadline = time.time() + timeout
        while not any(e.get("method") == event for e in self.events):
            self.events.append(self._read_message(deadline))

    def close(self):
        try:
            self.call("Browser.close", timeout=10)
        except Exception:
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()


def page_errors(events):
    """Console errors, uncaught exceptions and failed loads of the page."""
    errors = []
    for e in events:
        method, params = e.get("method"), e.get("params", {})
        if method == "Runtime.consoleAPICalled" and \
                params.get("type") in ("error", "assert"):
            errors.append("console: %s" % [a.get("value") for a in
                                           params.get("args", [])])
        elif method == "Runtime.exceptionThrown":
            errors.append("exception: %s" % params.get("exceptionDetails"))
        elif method == "Log.entryAdded" and \
                params.get("entry", {}).get("level") == "error":
            errors.append("log: %s" % params["entry"].get("text"))
    return errors


IMAGES_JS = """JSON.stringify(Array.from(document.images).map(i => {
  const r = i.getBoundingClientRect();
  return {alt: i.alt, complete: i.complete, width: i.naturalWidth,
          x: r.left + window.scrollX, y: r.top + window.scrollY,
          w: r.width, h: r.height};
}))"""


def check(browser, url, screenshot, min_charts):
    target = browser.call("Target.createTarget", {"url": "about:blank"})
    session = browser.call("Target.attachToTarget",
                           {"targetId": target["targetId"], "flatten": True})
    session = session["sessionId"]
    for domain in ("Runtime", "Log", "Page"):
        browser.call(domain + ".enable", session=session)
    browser.call("Page.navigate", {"url": url}, session=session)
    browser.wait_for("Page.loadEventFired")
    images = json.loads(browser.call(
        "Runtime.evaluate", {"expression": IMAGES_JS, "returnByValue": True},
        session=session)["result"]["value"])
    failures = page_errors(browser.events)
    failures += ["image '%s' did not decode" % i["alt"] for i in images
                 if not i["complete"] or i["width"] == 0]
    charts = [i for i in images if "cumulative distribution" in i["alt"] or
              "success ratio" in i["alt"]]
    if len(charts) < min_charts:
        failures.append("%d chart images, expected at least %d" %
                        (len(charts), min_charts))
    for chart in charts:
        clip = {"x": chart["x"], "y": chart["y"], "width": chart["w"],
                "height": chart["h"], "scale": 1}
        png = base64.b64decode(browser.call(
            "Page.captureScreenshot",
            {"format": "png", "clip": clip, "captureBeyondViewport": True},
            session=session)["data"])
        ink, coloured = ink_fractions(png)
        print("chart '%s': %.0fx%.0f px, %.1f %% ink, %.2f %% coloured" %
              (chart["alt"], chart["w"], chart["h"], 100 * ink,
               100 * coloured))
        if ink < MIN_INK_FRACTION or coloured < MIN_COLOURED_FRACTION:
            failures.append("chart '%s' is blank in the screenshot" %
                            chart["alt"])
    if screenshot:
        size = json.loads(browser.call(
            "Runtime.evaluate",
            {"expression": "JSON.stringify([document.documentElement."
                           "scrollWidth, document.documentElement."
                           "scrollHeight])", "returnByValue": True},
            session=session)["result"]["value"])
        clip = {"x": 0, "y": 0, "width": size[0],
                "height": min(size[1], MAX_SCREENSHOT_HEIGHT), "scale": 1}
        with open(screenshot, "wb") as f:
            f.write(base64.b64decode(browser.call(
                "Page.captureScreenshot",
                {"format": "png", "clip": clip, "captureBeyondViewport": True},
                session=session)["data"]))
    print("%d images, %d charts, %d problems" %
          (len(images), len(charts), len(failures)))
    return failures


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("report")
    parser.add_argument("--screenshot", default="")
    parser.add_argument("--min-charts", type=int, default=1)
    args = parser.parse_args()
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if not chromium:
        print("chromium is not installed: skipped")
        return SKIP
    browser = Browser(chromium, 1280, 1024)
    try:
        failures = check(browser, "file://" + os.path.abspath(args.report),
                         args.screenshot, args.min_charts)
    finally:
        browser.close()
    for f in failures:
        print("FAIL: " + f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
