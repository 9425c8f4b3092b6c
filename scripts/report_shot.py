#!/usr/bin/env python3
"""Loads HTML files in one headless Chromium over the DevTools protocol (--remote-debugging-pipe:
NUL-terminated JSON on file descriptors 3 and 4, no network port, standard library only). For
each job: fails on any console message, log entry or uncaught exception, checks that every
element id listed exists and that the page embeds the expected number of PNG figures, and saves
a screenshot of one element alone (its bounding box, beyond the viewport if need be) and, when
asked, of the top of the page (1200 x 1600).

  report_shot.py --browser chromium JOBS
  JOBS: one a line, tab-separated: HTML  IDS(comma-separated)  SHOT_ID  OUT.png  PAGE.png|-  FIGURES|-1

Exit status 0 when every page loaded cleanly and every element exists, 1 otherwise (one line on
stderr saying what was wrong).
"""
import argparse
import base64
import json
import os
import subprocess
import sys
import time


class Pipe:
    def __init__(self, browser):
        to_r, to_w = os.pipe()      # we write commands, chromium reads fd 3
        from_r, from_w = os.pipe()  # chromium writes fd 4, we read
        # The child keeps its descriptors (close_fds=False) so that 3 and 4 survive; ours are not
        # inheritable (os.pipe's default), so only the two dup2'd ones reach chromium.
        def child():
            # Through fresh descriptors first: to_r or from_w may already be 3 or 4.
            r, w = os.dup(to_r), os.dup(from_w)
            os.dup2(r, 3)
            os.dup2(w, 4)
            os.set_inheritable(3, True)
            os.set_inheritable(4, True)
        self.proc = subprocess.Popen(
            [browser, "--headless", "--no-sandbox", "--disable-gpu", "--remote-debugging-pipe",
             "--no-first-run", "--hide-scrollbars", "--user-data-dir=" + os.environ.get("SHOT_PROFILE", "/tmp/report-shot-profile"),
             "about:blank"],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            preexec_fn=child, close_fds=False)
        os.close(to_r)
        os.close(from_w)
        self.w, self.r = to_w, from_r
        self.buf = b""
        self.next_id = 0
        self.events = []

    def send(self, method, params=None, session=None):
        self.next_id += 1
        msg = {"id": self.next_id, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        os.write(self.w, json.dumps(msg).encode() + b"\0")
        while True:
            m = self.read()
            if m.get("id") == self.next_id:
                if "error" in m:
                    raise RuntimeError(method + ": " + json.dumps(m["error"]))
                return m.get("result", {})
            self.events.append(m)

    def read(self):
        while b"\0" not in self.buf:
            chunk = os.read(self.r, 1 << 20)
            if not chunk:
                raise RuntimeError("chromium closed the pipe")
            self.buf += chunk
        line, self.buf = self.buf.split(b"\0", 1)
        return json.loads(line)

    def wait_event(self, method, timeout):
        end = time.time() + timeout
        for i, e in enumerate(self.events):
            if e.get("method") == method:
                return self.events.pop(i)
        while time.time() < end:
            e = self.read()
            if e.get("method") == method:
                return e
            self.events.append(e)
        raise RuntimeError("timed out waiting for " + method)

    def close(self):
        try:
            self.send("Browser.close")
        except Exception:
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()


def check(b, job):
    """One page: job = (html, ids, shot, out, page, figures). Returns an error line or None."""
    html, ids, shot_id, out, page, figures = job
    target = b.send("Target.createTarget", {"url": "about:blank"})["targetId"]
    s = b.send("Target.attachToTarget", {"targetId": target, "flatten": True})["sessionId"]
    b.events.clear()
    for domain in ("Page", "Runtime", "Log"):
        b.send(domain + ".enable", session=s)
    b.send("Emulation.setDeviceMetricsOverride", {"width": 1200, "height": 1600, "deviceScaleFactor": 1, "mobile": False}, session=s)
    b.send("Page.navigate", {"url": "file://" + os.path.abspath(html)}, session=s)
    b.wait_event("Page.loadEventFired", 60)
    problems = [e for e in b.events if e.get("method") in ("Runtime.consoleAPICalled", "Runtime.exceptionThrown", "Log.entryAdded")]
    if problems:
        return "console messages in %s: %s" % (html, json.dumps(problems)[:2000])
    def evaluate(js):
        return b.send("Runtime.evaluate", {"expression": js, "returnByValue": True}, session=s)["result"]["value"]
    ids = [i for i in ids.split(",") if i] + [shot_id]
    found = json.loads(evaluate("JSON.stringify(%s.map(i => document.getElementById(i) !== null))" % json.dumps(ids)))
    missing = [i for i, f in zip(ids, found) if not f]
    if missing:
        return "%s has no element %s" % (html, ", ".join("#" + i for i in missing))
    if figures >= 0:
        n = evaluate("document.querySelectorAll('img[src^=\"data:image/png;base64,\"]').length")
        if n != figures:
            return "%s embeds %d figures, expected %d" % (html, n, figures)
    x, y, w, h = json.loads(evaluate(
        "(() => { const r = document.getElementById(%s).getBoundingClientRect();"
        " return JSON.stringify([r.left + window.scrollX, r.top + window.scrollY, r.width, r.height]); })()" % json.dumps(shot_id)))
    if w < 1 or h < 1:
        return "#%s in %s has no size (%gx%g)" % (shot_id, html, w, h)
    shot = b.send("Page.captureScreenshot", {"format": "png", "captureBeyondViewport": True,
                                              "clip": {"x": x, "y": y, "width": w, "height": h, "scale": 1}}, session=s)
    with open(out, "wb") as f:
        f.write(base64.b64decode(shot["data"]))
    if page:
        shot = b.send("Page.captureScreenshot", {"format": "png"}, session=s)
        with open(page, "wb") as f:
            f.write(base64.b64decode(shot["data"]))
    b.send("Target.closeTarget", {"targetId": target})
    return None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--browser", required=True)
    ap.add_argument("jobs", help="file of jobs, one a line, tab-separated: HTML IDS SHOT_ID OUT.png PAGE.png|- FIGURES|-1")
    a = ap.parse_args()
    jobs = []
    with open(a.jobs) as f:
        for line in f:
            if line.strip():
                html, ids, shot, out, page, figures = line.rstrip("\n").split("\t")
                jobs.append((html, ids, shot, out, None if page == "-" else page, int(figures)))
    b = Pipe(a.browser)
    try:
        for job in jobs:
            error = check(b, job)
            if error:
                print("report_shot: " + error, file=sys.stderr)
                return 1
            print("report_shot: %s loads without console messages; #%s in %s" % (job[0], job[2], job[3]))
        return 0
    finally:
        b.close()


if __name__ == "__main__":
    sys.exit(main())
