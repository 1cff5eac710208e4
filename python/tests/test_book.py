"""The Python blocks of README and the book marked `<!-- run by python/tests/test_book.py -->`,
run as a reader would: from a folder laid out like the clone's root (its `assets/`), in order."""

import os
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
MARKED = re.compile(r"^<!-- run by python/tests/test_book\.py -->\n```python\n(.*?)^```", re.M | re.S)


def marked_blocks():
    files = [ROOT / "README.md"] + sorted((ROOT / "docs").rglob("*.md"))
    for f in files:
        text = f.read_text()
        for m in MARKED.finditer(text):
            yield f"{f.relative_to(ROOT)}:{text[: m.start()].count(chr(10)) + 2}", m.group(1)


def test_the_marked_python_blocks_run_as_written(tmp_path):
    blocks = list(marked_blocks())
    assert len(blocks) >= 2, "README's and the Python chapter's snippets are not marked"
    (tmp_path / "assets").symlink_to(ROOT / "assets")
    here = os.getcwd()
    os.chdir(tmp_path)
    try:
        for where, code in blocks:
            exec(compile(code, where, "exec"), {"__name__": "__book__"})
            # What the snippets record is there and is a Rerun file.
            assert (tmp_path / "obj.rrd").read_bytes()[:4] == b"RRF2", where
            (tmp_path / "obj.rrd").unlink()
    finally:
        os.chdir(here)
