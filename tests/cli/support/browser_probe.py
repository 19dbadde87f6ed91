#!/usr/bin/env python3
"""Open an HTML report in headless Chromium and print what a reader's window shows, as JSON.

    browser_probe.py REPORT.html [--width 1400] [--chromium /usr/bin/chromium]

Prints {"scroll_width": px, "inner_width": px, "scroll_height": px, "svgs": n, "tables": n,
"errors": [...], "too_wide": [...], "broken_links": [...]}: the page's width against the
window's, the number of SVG plots and tables, every script error, failed resource and
console.error, the first elements reaching past the window's right edge (every <details> opened), and in-page links
without a target. The report is copied with a small probe script in front;
the original is not touched. Exit 0 when the probe ran, 1 otherwise.
"""
import argparse
import html
import json
import pathlib
import re
import subprocess
import sys
import tempfile

PROBE = """<script>
window.__errors = [];
window.addEventListener('error', e => window.__errors.push(
  e.message ? 'script: ' + e.message : 'resource: ' + ((e.target && (e.target.src || e.target.href)) || '?')), true);
const __consoleError = console.error;
console.error = (...a) => { window.__errors.push('console: ' + a.join(' ')); __consoleError(...a); };
window.addEventListener('load', () => {
  // Measured with every folded section open, as a reader who opens them all sees the page.
  document.querySelectorAll('details').forEach(e => { e.open = true; });
  const d = document.documentElement, w = window.innerWidth;
  const wide = [...document.querySelectorAll('body *')]
    .filter(e => e.getBoundingClientRect().right > w + 1)
    .slice(0, 8).map(e => e.tagName.toLowerCase() + ' ' + Math.round(e.getBoundingClientRect().right) + ' px');
  const p = document.createElement('pre');
  p.id = '__probe';
  p.textContent = JSON.stringify({scroll_width: d.scrollWidth, inner_width: w, scroll_height: d.scrollHeight,
    svgs: document.querySelectorAll('svg').length, tables: document.querySelectorAll('table').length,
    errors: window.__errors, too_wide: wide,
    broken_links: [...document.querySelectorAll("a[href^='#']")].map(a => a.getAttribute('href').slice(1))
      .filter(id => !document.getElementById(id))});
  document.body.appendChild(p);
});
</script>"""


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("report")
    parser.add_argument("--width", type=int, default=1400)
    parser.add_argument("--chromium", default="/usr/bin/chromium")
    args = parser.parse_args()
    text = pathlib.Path(args.report).read_text(encoding="utf-8")
    m = re.search(r"<head[^>]*>", text, re.I)
    text = text[:m.end()] + PROBE + text[m.end():] if m else PROBE + text
    with tempfile.TemporaryDirectory() as tmp:
        page = pathlib.Path(tmp) / "report.html"
        page.write_text(text, encoding="utf-8")
        r = subprocess.run([args.chromium, "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                            f"--user-data-dir={tmp}/profile", f"--window-size={args.width},900",
                            "--virtual-time-budget=5000", "--dump-dom", page.as_uri()],
                           capture_output=True, text=True, timeout=180)
    found = re.search(r'<pre id="__probe">(.*?)</pre>', r.stdout, re.S)
    if not found:
        print(json.dumps({"error": "no probe output", "exit": r.returncode, "stderr": r.stderr[-500:]}))
        return 1
    print(html.unescape(found.group(1)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
