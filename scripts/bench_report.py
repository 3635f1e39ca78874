#!/usr/bin/env python3
"""Benchmark of report.html (docs/report.md): its size and the time to its first frame in headless
Chromium, for the default scene's run (10 trials) or a given run folder. Prints one JSON document.

    scripts/bench_report.py [--graspsim build/default/bin/graspsim] [--run-dir DIR] [--repeats 5]

Without --run-dir it runs `graspsim run --no-wall-time --no-snapshots` into a temporary folder first.
Load time: from the start of navigation (performance.timeOrigin) to the page's first rendered frame
(window.__report.firstFrameMs), and the wall time of the WebDriver navigation until the page is ready;
the median and the range of --repeats loads, each in a fresh tab state (the page reloaded).
"""
import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "tests", "browser"))
import webdriver  # noqa: E402


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--graspsim", default=os.path.join(HERE, "..", "build", "default", "bin", "graspsim"))
    p.add_argument("--run-dir", default=None)
    p.add_argument("--repeats", type=int, default=5)
    a = p.parse_args()
    tmp = None
    run_dir = a.run_dir
    if run_dir is None:
        tmp = tempfile.mkdtemp(prefix="graspsim-bench-report-")
        run_dir = os.path.join(tmp, "run")
        subprocess.run([a.graspsim, "run", "--out", run_dir, "--no-wall-time", "--no-snapshots", "--quiet"],
                       check=False)
    page = os.path.join(run_dir, "report.html")
    with open(os.path.join(run_dir, "trials.json")) as f:
        trials = json.load(f)["trials"]
    with open(page, encoding="utf-8") as f:
        text = f.read()
    sizes = {"report_html_bytes": os.path.getsize(page)}
    for sid in ("src-three", "src-orbit", "src-app", "graspsim-data", "graspsim-trials"):
        start = text.find('id="%s">' % sid)
        end = text.find("</script>", start)
        sizes[sid.replace("-", "_") + "_bytes"] = len(text[start:end].encode()) - len('id="%s">' % sid)
    first_frame, ready_wall = [], []
    with webdriver.Browser() as b:
        for _ in range(a.repeats):
            t0 = time.time()
            b.get("file://" + os.path.abspath(page))
            while not b.js("return !!(window.__report && window.__report.ready)"):
                if time.time() - t0 > 60:
                    raise SystemExit("the page did not draw within 60 s: %s" % b.js("return window.__errors"))
                time.sleep(0.02)
            ready_wall.append(time.time() - t0)
            first_frame.append(b.js("return window.__report.firstFrameMs") / 1000.0)
        errors = b.js("return window.__errors")
    out = {
        "bench": "report",
        "page": page,
        "trials": len(trials),
        "timelines": sum(1 for t in trials if t.get("timeline")),
        "sizes": sizes,
        "first_frame_s": {"median": statistics.median(first_frame), "min": min(first_frame), "max": max(first_frame)},
        "ready_wall_s": {"median": statistics.median(ready_wall), "min": min(ready_wall), "max": max(ready_wall)},
        "repeats": a.repeats,
        "targets": {"size_bytes_below": 5 * 1024 * 1024, "first_frame_s_below": 2.0},
        "errors": errors,
    }
    print(json.dumps(out, indent=2))
    if tmp:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
