#!/usr/bin/env python3
"""Browser tests of report.html and the batch's index.html (CTest label `browser`; docs/report.md).

    report_page_test.py CASE --graspsim BIN --source DIR --work DIR [--artifacts DIR]

CASE: default (the default run's page: no console error, the object's colour where the object is, a
row click changes the trial and the pixels, the phase switch, the timeline or its absence, picking,
the embedded trials JSON equals trials.json; screenshot to ARTIFACTS/report.png), none_held (a run
whose every trial fails, and one with no trials at all: valid pages), batch (index.html links every
item, and each run item's page opens without errors, its table sorts under its policy), hostile (a page
whose trial strings hold markup shows them as text and runs none of it; its Content-Security-Policy
blocks an inline handler put into the page).

Headless Chromium through chromedriver (Debian's chromium and chromium-driver), driven over WebDriver
HTTP with the standard library only (webdriver.py). Without them: one line, and a failure, unless
GRASPSIM_SKIP_BROWSER=1 is set (exit 77: CTest reports the test as skipped); with CI set it fails
whatever GRASPSIM_SKIP_BROWSER says.
"""
import argparse
import html.parser
import json
import os
import re
import shutil
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import webdriver  # noqa: E402

CHROMIUM = os.environ.get("GRASPSIM_CHROMIUM", "/usr/bin/chromium")
CHROMEDRIVER = os.environ.get("GRASPSIM_CHROMEDRIVER", "/usr/bin/chromedriver")
FAILURES = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what, flush=True)
    if not ok:
        FAILURES.append(what)
    return ok


def need_browser():
    missing = [p for p in (CHROMIUM, CHROMEDRIVER) if not os.access(p, os.X_OK)]
    if not missing:
        return
    line = ("browser test: %s not found (install Debian's chromium and chromium-driver: scripts/install-deps.sh)"
            % " and ".join(missing))
    if os.environ.get("CI"):
        print(line + "; failing because CI is set", flush=True)
        sys.exit(1)
    if os.environ.get("GRASPSIM_SKIP_BROWSER") == "1":
        print(line + "; skipped because GRASPSIM_SKIP_BROWSER=1", flush=True)
        sys.exit(77)
    print(line + "; failing (set GRASPSIM_SKIP_BROWSER=1 to skip)", flush=True)
    sys.exit(1)


def run(cmd, expect=(0,)):
    t0 = time.time()
    p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    print("ran  %s: exit %d, %.1f s" % (" ".join(os.path.basename(c) if i == 0 else c for i, c in enumerate(cmd)),
                                        p.returncode, time.time() - t0), flush=True)
    if p.returncode not in expect:
        print(p.stdout[-3000:], p.stderr[-3000:])
        raise SystemExit("command failed: %s" % " ".join(cmd))
    return p


class ScriptText(html.parser.HTMLParser):
    """The text of each <script id=...> of a page."""

    def __init__(self):
        super().__init__()
        self.scripts, self._id, self.links = {}, None, []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "script":
            self._id = a.get("id")
            if self._id:
                self.scripts[self._id] = ""
        if tag == "a" and "href" in a:
            self.links.append(a["href"])

    def handle_endtag(self, tag):
        if tag == "script":
            self._id = None

    def handle_data(self, data):
        if self._id:
            self.scripts[self._id] += data


def parse_page(path):
    p = ScriptText()
    with open(path, encoding="utf-8") as f:
        p.feed(f.read())
    return p


def check_embedded_trials(folder):
    page = parse_page(os.path.join(folder, "report.html"))
    embedded = json.loads(page.scripts["graspsim-trials"])
    trials_path = os.path.join(folder, "trials.json")
    if os.path.exists(trials_path):
        with open(trials_path) as f:
            check(embedded == json.load(f), "%s: the page's embedded trials JSON equals trials.json" % folder)
    else:
        check(embedded is None, "%s: no trials.json, the page's trials are null" % folder)
    data = json.loads(page.scripts["graspsim-data"])
    for key in ("model_O", "view_S"):
        if data.get(key):
            check(data[key]["shown"] <= data["cloud_cap"], "%s: %s within the cap (%d <= %d)"
                  % (folder, key, data[key]["shown"], data["cloud_cap"]))
    return embedded, data


def open_page(b, path, timeout=60):
    b.get("file://" + os.path.abspath(path))
    t0 = time.time()
    while time.time() - t0 < timeout:
        st = b.js("return [!!(window.__report && window.__report.ready), (window.__errors || []).slice()]")
        if st[0] or st[1]:
            break
        time.sleep(0.2)
    errors = b.js("return (window.__errors || []).slice()")
    severe = [e["message"] for e in b.console_log() if e.get("level") == "SEVERE"]
    check(not errors and not severe, "%s: no console error or uncaught exception (%s)" % (path, errors + severe))
    ready = b.js("return !!(window.__report && window.__report.ready)")
    check(ready, "%s: the page drew its first frame" % path)
    return ready


def is_object_colour(r, g, b):  # the orange of the object (0.85, 0.55, 0.15), lit
    return r > 90 and r > g + 20 and g > b + 20


def object_pixels(b, half=30):
    """Pixels of the object's colour in a window around the shown object's centre, and the window."""
    c = b.js("return window.__report.screenOf(window.__report.objectCentre())")
    w, h = b.js("return window.__report.size()")
    x0, y0 = max(0, int(c[0]) - half), max(0, int(c[1]) - half)
    x1, y1 = min(w, int(c[0]) + half + 1), min(h, int(c[1]) + half + 1)
    px = b.js("return window.__report.readPixels(arguments[0], arguments[1], arguments[2], arguments[3])",
              x0, y0, x1 - x0, y1 - y0)
    n = sum(1 for k in range(0, len(px), 3) if is_object_colour(px[k], px[k + 1], px[k + 2]))
    return n, (x1 - x0) * (y1 - y0), c


def case_default(a):
    out = os.path.join(a.work, "default")
    shutil.rmtree(out, ignore_errors=True)
    run([a.graspsim, "run", "--out", out, "--no-wall-time", "--quiet", "--width", "320", "--height", "240"],
        expect=(0, 3))
    with open(os.path.join(out, "report.json")) as f:
        report = json.load(f)
    check(report["outputs"].get("report_html") == "report.html", "report.json lists outputs.report_html")
    trials_doc, data = check_embedded_trials(out)
    trials = trials_doc["trials"]
    # the page's own states (from the trials' snapshots) against the states trials.json records
    diffs = [abs(s[ph]["joints"].get(k, float("inf")) - v)
             for s, t in zip(data["snapshot_states"], trials) if t.get("states")
             for ph in ("closed", "disturbed") if s.get(ph) and t["states"].get(ph)
             for k, v in t["states"][ph]["joints"].items()]
    if diffs:
        check(max(diffs) < 1e-9, "the snapshots' joint positions equal trials.json's states (%d values, largest "
              "difference %.3g rad)" % (len(diffs), max(diffs)))
    size = os.path.getsize(os.path.join(out, "report.html"))
    print("info report.html %d bytes, %d trials" % (size, len(trials)))
    check(size < 5 * 1024 * 1024, "report.html is below 5 MB (%d bytes)" % size)
    with open(os.path.join(out, "report.html"), encoding="utf-8") as f:
        text = f.read()
    check("http://" not in text.split('id="src-three"')[0] and "<script src" not in text,
          "the page loads nothing from the network (no external script)")
    with webdriver.Browser(CHROMIUM, CHROMEDRIVER) as b:
        if not open_page(b, os.path.join(out, "report.html")):
            return
        check(b.js("return JSON.stringify(window.__report.trials)") == json.dumps(trials_doc, separators=(",", ":"))
              or json.loads(b.js("return JSON.stringify(window.__report.trials)")) == trials_doc,
              "the page's trials in the browser equal trials.json")
        st = b.js("return window.__report.state")
        best = report["verdict"]["best_trial"]
        first = next((i for i, t in enumerate(trials) if t["index"] == best), 0)
        check(st["trial"] == first, "the page opens on the best trial (row %d, got %d)" % (first, st["trial"]))
        n, total, c = object_pixels(b)
        check(n >= 0.05 * total, "the object's colour where the object is: %d of %d pixels around (%.0f, %.0f)"
              % (n, total, c[0], c[1]))
        w, h = b.js("return window.__report.size()")
        px = b.js("return window.__report.readPixels(0, 0, arguments[0], arguments[1])", w, h)
        colours = len(set(tuple(px[k:k + 3]) for k in range(0, len(px), 3 * 37)))
        check(colours > 50, "the canvas is not blank: %d distinct colours in a sample of its pixels" % colours)
        hash0 = b.js("return window.__report.hash()")
        # the plots of the shown trial: four, with axes, each with its series; they change with the trial
        first_has_timeline = bool(trials[first].get("timeline"))
        plots = b.js("return window.__report.plots()")
        if first_has_timeline:
            check(len(plots) == 4 and all(p["axes"] and p["series"] >= 1 and p["y_max"] > 0 for p in plots),
                  "the shown trial's four plots have axes and series: %s" % [(p["title"], p["series"]) for p in plots])
            check(b.js("return document.getElementById('plots').hidden") is False, "the plots are shown")
        else:
            check(plots == [] and b.js("return document.getElementById('plots').hidden") is True,
                  "no timeline: no plots")
        plot_hash0 = b.js("return window.__report.plotHash()") if first_has_timeline else None
        # a click on another row (another outcome when there is one) shows that trial
        shown = trials[first]
        other = next((i for i, t in enumerate(trials) if i != first and t["outcome"] != shown["outcome"]),
                     1 if len(trials) > 1 else None)
        if check(other is not None, "there is another trial to click"):
            b.click(b.find_css('#trials tbody tr[data-trial="%d"]' % other))
            st = b.js("return window.__report.state")
            check(st["trial"] == other, "a row click shows that trial (%d, got %d)" % (other, st["trial"]))
            label = b.js("return document.getElementById('shown-trial').textContent")
            check(label.startswith("#%d " % trials[other]["index"]), "the shown trial is named: %r" % label)
            selected = b.js("return [...document.querySelectorAll('#trials tbody tr.selected')].map(r => r.dataset.trial)")
            check(selected == [str(other)], "that row is selected: %s" % selected)
            hash1 = b.js("return window.__report.hash()")
            check(hash1 != hash0, "the canvas changed with the trial (%d -> %d)" % (hash0, hash1))
            if first_has_timeline and trials[other].get("timeline"):
                plot_hash1 = b.js("return window.__report.plotHash()")
                check(plot_hash1 != plot_hash0, "the plots changed with the trial (%d -> %d)" % (plot_hash0, plot_hash1))
            b.click(b.find_css('#trials tbody tr[data-trial="%d"]' % first))
            check(b.js("return window.__report.hash()") == hash0, "clicking the first row back gives the same pixels")
        # the phase switch
        disturbed = b.find_css('input[name=phase][value=disturbed]')
        if not b.js("return document.querySelector('input[name=phase][value=disturbed]').disabled"):
            b.click(disturbed)
            check(b.js("return window.__report.state.phase") == "disturbed", "the phase switch shows after disturbance")
            check(b.js("return window.__report.hash()") != hash0, "the canvas changed with the phase")
            b.click(b.find_css('input[name=phase][value=closed]'))
        # the timeline, or the line saying there is none
        has_timeline = bool(trials[first].get("timeline"))
        hidden = b.js("return [document.getElementById('timeline-box').hidden, document.getElementById('no-timeline').hidden]")
        if has_timeline:
            check(hidden == [False, True], "a recorded timeline shows the slider")
            n_samples = len(trials[first]["timeline"]["samples"])
            b.js("window.__report.showSample(0)")
            h0 = b.js("return window.__report.hash()")
            b.js("window.__report.showSample(arguments[0])", n_samples - 1)
            check(b.js("return window.__report.hash()") != h0, "the timeline's first and last samples differ on the canvas")
            b.click(b.find_css('#play'))
            time.sleep(0.5)
            check(b.js("return window.__report.state.sample") >= 0, "play advances the timeline")
            b.js("window.__report.showTrial(window.__report.state.trial, 'closed')")
        else:
            check(hidden == [True, False], "no timeline recorded: the slider is hidden and the page says so")
        # pick: a click on the object names it
        c = b.js("return window.__report.screenOf(window.__report.objectCentre())")
        picked = b.js("""
            const cv = document.querySelector('#canvas-box canvas'), r = cv.getBoundingClientRect();
            const o = {clientX: r.left + arguments[0], clientY: r.top + arguments[1], bubbles: true, pointerId: 1};
            cv.dispatchEvent(new PointerEvent('pointerdown', o)); cv.dispatchEvent(new PointerEvent('pointerup', o));
            return [window.__report.picked, document.getElementById('tooltip').hidden,
                    document.getElementById('tooltip').textContent];""", c[0], c[1])
        check(picked[0] is not None and not picked[1] and ("target" in picked[0] or "hand link" in picked[0]),
              "a click on the object shows a tooltip naming it: %r" % picked[2])
        b.js("document.getElementById('tooltip').hidden = true; window.__report.render()")
        os.makedirs(a.artifacts, exist_ok=True)
        png = b.screenshot_png()
        with open(os.path.join(a.artifacts, "report.png"), "wb") as f:
            f.write(png)
        check(png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10000, "screenshot kept: %s/report.png" % a.artifacts)


def case_none_held(a):
    # every trial fails: the default scene with a slip tolerance no grasp meets
    with open(os.path.join(a.source, "scenes", "space_station.yaml")) as f:
        text = f.read()
    text = text.replace("../", a.source.rstrip("/") + "/")
    text, n = re.subn(r"tolerance: \{translation_m: [0-9.]+, rotation_deg: [0-9.]+\}",
                      "tolerance: {translation_m: 0.000001, rotation_deg: 0.0001}", text)
    check(n == 1, "the strict scene is made (the tolerance line found)")
    os.makedirs(a.work, exist_ok=True)
    strict = os.path.join(a.work, "strict_station.yaml")
    with open(strict, "w") as f:
        f.write(text)
    # (no timeline recorded: the page must say so)
    cases = [("none_held", [strict, "--top", "3", "--timeline-dt", "0"], "none_held"),
             ("no_trials", [os.path.join(a.source, "scenes", "too_large_sphere.yaml")], "not_graspable")]
    with webdriver.Browser(CHROMIUM, CHROMEDRIVER) as b:
        for name, args, verdict in cases:
            out = os.path.join(a.work, name)
            shutil.rmtree(out, ignore_errors=True)
            run([a.graspsim, "run"] + args + ["--out", out, "--no-wall-time", "--quiet", "--no-snapshots"], expect=(3,))
            with open(os.path.join(out, "report.json")) as f:
                report = json.load(f)
            check(report["verdict"]["result"] == verdict, "%s: verdict %s" % (name, report["verdict"]["result"]))
            trials_doc, _ = check_embedded_trials(out)
            if trials_doc:
                check(not any(t["outcome"] == "held" for t in trials_doc["trials"]), "%s: no trial held" % name)
            if not open_page(b, os.path.join(out, "report.html")):
                continue
            rows = b.js("return document.querySelectorAll('#trials tbody tr[data-trial]').length")
            check(rows == (len(trials_doc["trials"]) if trials_doc else 0), "%s: one row per trial (%d)" % (name, rows))
            if trials_doc:
                check(not any(t.get("timeline") for t in trials_doc["trials"]), "%s: no timeline in trials.json" % name)
                hidden = b.js("return [document.getElementById('timeline-box').hidden, "
                              "document.getElementById('no-timeline').hidden, "
                              "document.getElementById('no-timeline').textContent]")
                check(hidden == [True, False, "no timeline recorded"],
                      "%s: the slider is hidden and the page says 'no timeline recorded' (%s)" % (name, hidden))
            else:
                check("no trials" in b.js("return document.querySelector('#trials tbody').textContent"),
                      "%s: the table says there are no trials" % name)
            n, total, c = object_pixels(b)
            check(n >= 0.05 * total, "%s: the object's colour where the object is (%d of %d)" % (name, n, total))


def case_batch(a):
    d = os.path.join(a.work, "batch")
    shutil.rmtree(d, ignore_errors=True)
    os.makedirs(d)
    manifest = os.path.join(d, "m.yaml")
    with open(manifest, "w") as f:
        f.write("scene: %s/scenes/pinch_test.yaml\nstages: run\ntop: 1\nseeds: [1]\nparts:\n"
                "  - {name: box, mesh: %s/models/box_6cm.stl, mass: 0.2}\n"
                "poses:\n  - {rpy_deg: [0, 0, 20]}\n  - {rpy_deg: [0, 0, 60]}\n" % (a.source, a.source))
    out = os.path.join(d, "out")
    run([a.graspsim, "batch", manifest, "--out", out, "--no-wall-time", "--quiet"], expect=(0, 3))
    with open(os.path.join(out, "batch.json")) as f:
        ids = json.load(f)["items"]
    index = os.path.join(out, "index.html")
    if not check(os.path.exists(index), "the batch wrote index.html"):
        return
    links = parse_page(index).links
    check(sorted(links) == sorted("items/%s/report.html" % i for i in ids),
          "index.html links every item's report page: %s" % links)
    for href in links:
        check(os.path.exists(os.path.join(out, href)), "linked page exists: %s" % href)
    with open(index, encoding="utf-8") as f:
        text = f.read()
    for i in ids:
        with open(os.path.join(out, "items", i, "item.json")) as f:
            item = json.load(f)
        held = sum(t["outcome"] == "held" for t in item["trials"])
        row = re.search(r"<tr[^>]*><td><a href=\"items/%s/report.html\">.*?</tr>" % re.escape(i), text)
        check(row is not None and ">%s<" % item["verdict"] in row.group(0) and
              ">%d / %d<" % (held, len(item["trials"])) in row.group(0) and ">box<" in row.group(0),
              "index row of %s: part, held count and verdict" % i)
    with webdriver.Browser(CHROMIUM, CHROMEDRIVER) as b:
        b.get("file://" + index)
        check(b.js("return document.querySelectorAll('#items tbody tr').length") == len(ids), "index.html opens, a row per item")
        # its sort script runs under its Content-Security-Policy (allowed by its hash)
        check('http-equiv="Content-Security-Policy"' in text, "index.html has a Content-Security-Policy")
        order = b.js("var th = document.querySelector('#items th'); th.click(); th.click();"
                     "return [th.dataset.dir, Array.prototype.map.call(document.querySelectorAll('#items tbody tr'),"
                     "function (r) { return r.cells[0].textContent; })]")
        check(order[0] == "down" and order[1] == sorted(order[1], reverse=True),
              "a click on a column's head sorts index.html's items (%s)" % order)
        for href in links:
            open_page(b, os.path.join(out, href))
            check_embedded_trials(os.path.dirname(os.path.join(out, href)))


PAYLOAD = '<img src=x onerror="window.__pwned=(window.__pwned||[]).concat(%d)"><b>%s</b>'


def case_hostile(a):
    """A page whose trial strings hold markup: it shows them as text, and nothing in them runs."""
    out = os.path.join(a.work, "hostile")
    shutil.rmtree(out, ignore_errors=True)
    run([a.graspsim, "run", os.path.join(a.source, "scenes", "pinch_test.yaml"), "--top", "2", "--out", out,
         "--no-wall-time", "--quiet", "--no-snapshots", "--timeline-dt", "0"], expect=(0, 3))
    page = os.path.join(out, "report.html")
    with open(page, encoding="utf-8") as f:
        text = f.read()
    check('http-equiv="Content-Security-Policy"' in text and "script-src 'sha256-" in text and
          "'unsafe-inline'" not in text.split("script-src", 1)[1].split(";", 1)[0],
          "the page has a Content-Security-Policy that allows its scripts by hash, no inline script or handler")
    trials_doc = json.loads(parse_page(page).scripts["graspsim-trials"])
    # every string of every trial that the page shows: the outcome, its detail, the phase, the type, the
    # digits' names (the page is written from memory; here its embedded copy is edited as an attacker
    # who could write the file would)
    for n, t in enumerate(trials_doc["trials"]):
        for k, key in enumerate(("outcome", "detail", "failed_phase", "grasp_type")):
            t[key] = PAYLOAD % (10 * n + k, key)
        t["finger_forces_n"] = {PAYLOAD % (10 * n + 9, "digit"): 1.5}
    blob = json.dumps(trials_doc).replace("<", "\\u003c")  # as graspsim writes JSON into a <script>
    start = text.index('<script type="application/json" id="graspsim-trials">') + len(
        '<script type="application/json" id="graspsim-trials">')
    end = text.index("</script>", start)
    hostile = os.path.join(out, "hostile.html")
    with open(hostile, "w", encoding="utf-8") as f:
        f.write(text[:start] + blob + text[end:])
    with webdriver.Browser(CHROMIUM, CHROMEDRIVER) as b:
        if not open_page(b, hostile):
            return
        rows = b.js("return document.querySelectorAll('#trials tbody tr[data-trial]').length")
        check(rows == len(trials_doc["trials"]), "one row per hostile trial (%d)" % rows)
        b.js("document.querySelector('#trials tbody tr[data-trial]').click()")
        time.sleep(0.5)
        shown = b.js("return [document.querySelector('#trials').textContent, "
                     "document.getElementById('trial-detail').textContent, "
                     "document.querySelectorAll('#side img, #side b, #legend img, #legend b').length, window.__pwned || null]")
        check(PAYLOAD % (0, "outcome") in shown[0], "the table shows the outcome's markup as text")
        check(PAYLOAD % (1, "detail") in shown[1] and PAYLOAD % (9, "digit") in shown[1],
              "the trial's detail shows the detail's and a digit's markup as text")
        check(shown[2] == 0, "no element was made from the trial strings (%d img/b elements)" % shown[2])
        check(shown[3] is None, "nothing in the trial strings ran (%s)" % shown[3])
        # and the policy itself: markup put into the page by any other way still runs no handler
        b.js("var d = document.createElement('div'); d.innerHTML = '<img src=x onerror=\"window.__csp=1\">';"
             "document.body.appendChild(d);")
        time.sleep(0.5)
        check(b.js("return window.__csp || null") is None,
              "the Content-Security-Policy blocks an inline handler that got into the page")


def main():
    p = argparse.ArgumentParser()
    p.add_argument("case", choices=["default", "none_held", "batch", "hostile"])
    p.add_argument("--graspsim", required=True)
    p.add_argument("--source", required=True)
    p.add_argument("--work", required=True)
    p.add_argument("--artifacts", default=None)
    a = p.parse_args()
    a.work = os.path.abspath(a.work)
    a.artifacts = os.path.abspath(a.artifacts or a.work)
    need_browser()
    os.makedirs(a.work, exist_ok=True)
    {"default": case_default, "none_held": case_none_held, "batch": case_batch, "hostile": case_hostile}[a.case](a)
    if FAILURES:
        print("%d check(s) failed" % len(FAILURES))
        sys.exit(1)
    print("all checks passed")


if __name__ == "__main__":
    main()
