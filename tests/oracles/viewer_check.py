"""Opens mpao's recordings by path in one official Rerun viewer, headless, as a user does, and
says for each whether the viewer shows it: run with that viewer's Python (rerun-sdk installed),
`python viewer_check.py OUT_DIR REC.rrd...`; prints one JSON line per recording.

Viewers with a control API (0.41: `rerun.experimental.ViewerClient`; 0.47: `rerun.Viewer`) are
spawned headless once; each recording is opened by path, the state polled until the load has
finished, then the recording shown, every view's reports, the viewer's warnings and errors
since the open, and a screenshot are taken. Older viewers (0.36) take `--screenshot-to` and
print their log on stderr, and the file must pass their CLI's `rrd verify`; a picture within 15 % of the welcome screen's pixels (what such a
viewer shows when it cannot read the file) means no recording is shown. A picture is blank when
it draws (almost) nothing in colour that the viewer does not show with nothing open
(`drawn_fraction`).
"""

import io
import json
import os
import re
import socket
import subprocess
import sys
import time

import numpy as np
from PIL import Image
import rerun as rr

# What every headless run says about the software renderer (Mesa's lavapipe, no GPU) or the
# machine, not about a recording.
# (The welcome screen's examples are fetched from the internet, which a test machine may lack.)
BENIGN = re.compile(r"software rasterizer|docker container|XDG_RUNTIME_DIR|graphics-issues|failed to load examples", re.I)


# Below this fraction drawn in colour, a picture is blank (the eval's curves, thin lines in
# four plots, draw ~0.2 %; an empty 3D view, "No data available", or a text log alone ~0).
BLANK = 0.0005


def pixels(png):
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=np.int16)


def changed_fraction(a, b):
    """Of two screenshots of one size, the fraction of pixels that differ visibly."""
    a, b = pixels(a), pixels(b)
    return float((np.abs(a - b).max(axis=2) > 30).mean()) if a.shape == b.shape else 1.0


def drawn_fraction(png, reference):
    """The fraction of the picture (below the top bar, above the time panel) in colour that the
    reference picture (the viewer showing nothing) does not have there: a mesh, a heat map, a
    plot's curves, a bar chart, an image. The viewer's own chrome, text and grid lines are grey,
    and its notices are in the reference too."""
    a = pixels(png)
    h = a.shape[0]
    rows = slice(int(0.08 * h), int(0.92 * h))
    body = a[rows]
    coloured = (body.max(axis=2) - body.min(axis=2)) > 40
    r = pixels(reference) if reference else None
    if r is not None and r.shape == a.shape:
        coloured &= np.abs(body - r[rows]).max(axis=2) > 30
    return float(coloured.mean())


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def with_api(Viewer, recs, out):
    kw = {"extra_args": ["--window-size", "1024x640"]} if "extra_args" in Viewer.spawn.__code__.co_varnames else {}
    v = Viewer.spawn(headless=True, port=free_port(), hide_welcome_screen=True, **kw)
    try:
        time.sleep(1.0)
        nothing = v.take_screenshot()
        with open(os.path.join(out, "nothing-open.png"), "wb") as f:
            f.write(nothing)
        for rec in recs:
            seen = max((e.sequence for e in v.get_logs()), default=None)
            problems, shown = [], None
            t0 = time.time()
            v.open([os.path.abspath(rec)])
            while time.time() - t0 < 90:
                st = v.get_state()
                if st.active_recording and not st.loading:
                    shown = str(st.active_recording)
                    break
                time.sleep(0.5)
            if shown is None:
                problems.append("shows no recording after 90 s")
            time.sleep(2.0)  # frames for the views to draw what arrived
            st = v.get_state()
            if not st.views:
                problems.append("no views")
            for view in st.views:
                for r in view.reports:
                    problems.append(f"view '{view.name}' reports {r.severity}: {r.summary}")
            png = v.take_screenshot()
            for e in v.get_logs(after_sequence=seen):
                if e.level in ("WARN", "ERROR") and not BENIGN.search(e.message):
                    problems.append(f"viewer {e.level.lower()}: {e.message}")
            report(rec, out, png, nothing, problems, shown, len(st.views))
            if st.active_recording is not None:
                v.close(store_ids=[st.active_recording])
    finally:
        v.quit()


def with_screenshot_to(recs, out):
    rerun = os.path.join(os.path.dirname(sys.executable), "rerun")
    args = [rerun, "--bind", "127.0.0.1", "--headless", "--window-size", "1024x640"]
    welcome_path = os.path.join(out, "welcome-screen.png")
    subprocess.run(args + ["--screenshot-to", welcome_path], capture_output=True, timeout=180)
    welcome = open(welcome_path, "rb").read()
    for rec in recs:
        png_path = os.path.join(out, os.path.basename(rec) + ".png")
        p = subprocess.run(args + ["--screenshot-to", png_path, rec], capture_output=True, text=True, timeout=180)
        problems = []
        if p.returncode != 0:
            problems.append(f"exit {p.returncode}")
        # Such a viewer says nothing when it cannot read a file; its own CLI does.
        verify = subprocess.run([rerun, "rrd", "verify", rec], capture_output=True, text=True, timeout=180)
        if verify.returncode != 0:
            tail = (verify.stderr or verify.stdout).strip().splitlines()
            problems.append(f"rerun rrd verify: {tail[-1] if tail else verify.returncode}")
        for line in (p.stdout + p.stderr).splitlines():
            plain = re.sub(r"\x1b\[[0-9;]*m", "", line)
            if re.search(r"\b(WARN|ERROR)\b|^Error", plain) and not BENIGN.search(plain):
                problems.append(plain.strip())
        png = open(png_path, "rb").read() if os.path.exists(png_path) else b""
        if png and changed_fraction(png, welcome) < 0.15:
            problems.append("shows the welcome screen, no recording")
        report(rec, out, png, welcome, problems, None, None)


def report(rec, out, png, reference, problems, shown, views):
    drawn = drawn_fraction(png, reference) if png else 0.0
    if drawn < BLANK:
        problems.append(f"blank picture ({drawn:.2%} drawn)")
    if png:
        with open(os.path.join(out, os.path.basename(rec) + ".png"), "wb") as f:
            f.write(png)
    print(json.dumps({"recording": rec, "viewer": rr.__version__, "shown": shown, "views": views,
                      "drawn": round(drawn, 4), "problems": problems}), flush=True)


def main():
    out, recs = sys.argv[1], sys.argv[2:]
    os.makedirs(out, exist_ok=True)
    Viewer = getattr(rr, "Viewer", None)
    if Viewer is None:
        try:
            from rerun.experimental import ViewerClient as Viewer
        except ImportError:
            Viewer = None
    api = Viewer is not None and all(hasattr(Viewer, m) for m in ("spawn", "open", "get_state", "take_screenshot", "get_logs"))
    if api:
        with_api(Viewer, recs, out)
    else:
        with_screenshot_to(recs, out)


if __name__ == "__main__":
    main()
