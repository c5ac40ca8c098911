"""``results/index.html``: every scenario's checks (analytic expectation against co-simulated value, PASS or
FAIL), plots and tables, sweeps and the analytic charts, in one page readable offline.

The page is built from the ``checks.json`` and ``sweep.json`` files that ``frictionfmu run`` and
``frictionfmu sweep`` leave in ``results/<scenario>/``, and from ``results/charts/*.png``. It links images
and tables by relative paths and has no external assets: styles are inline, and a few lines of inline
script mark an image that does not load (the ``<body>`` attributes ``data-images-loaded`` and
``data-images-broken`` count them, so a headless browser can check the page).
"""

from __future__ import annotations

import html
import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .runner import Outcome, read_outcome
from .sweep_study import SweepOutcome, read_sweep_outcome

CSS = """
body { font-family: -apple-system, "Segoe UI", Helvetica, Arial, sans-serif; margin: 1.5em auto;
       max-width: 1150px; padding: 0 1em; color: #1d1d1f; background: #fff; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; } h2 { margin-top: 1.8em; border-bottom: 2px solid #ddd; }
h3 { margin-top: 1.2em; }
table { border-collapse: collapse; margin: 0.6em 0; font-size: 0.88em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.5em; text-align: left; vertical-align: top; }
th { background: #f3f3f3; }
.PASS { color: #0a7a2f; font-weight: bold; } .FAIL, .ERROR { color: #b00020; font-weight: bold; }
.status { display: inline-block; padding: 0.1em 0.6em; border-radius: 0.3em; color: #fff; font-size: 0.85em; }
.status.PASS { background: #0a7a2f; color: #fff; }
.status.FAIL, .status.ERROR { background: #b00020; color: #fff; }
figure { display: inline-block; margin: 0.5em 1em 0.5em 0; vertical-align: top; }
figure img { max-width: 540px; border: 1px solid #ddd; } figcaption { font-size: 0.8em; color: #555; }
img.broken { outline: 3px solid #b00020; min-width: 200px; min-height: 60px; }
pre.error { background: #fff0f0; border-left: 4px solid #b00020; padding: 0.5em; white-space: pre-wrap; }
.muted { color: #666; font-size: 0.9em; } nav a { margin-right: 0.8em; }
#broken-banner { display: none; background: #b00020; color: #fff; padding: 0.4em; }
"""

SCRIPT = """
window.addEventListener("load", function () {
  var ok = 0, bad = 0;
  document.querySelectorAll("img").forEach(function (im) {
    var good = im.complete && im.naturalWidth > 0;
    im.setAttribute("data-loaded", good ? "true" : "false");
    if (good) { ok++; } else { bad++; im.classList.add("broken"); }
  });
  document.body.setAttribute("data-images-loaded", ok);
  document.body.setAttribute("data-images-broken", bad);
  if (bad) { var b = document.getElementById("broken-banner"); b.style.display = "block";
             b.textContent = bad + " image(s) failed to load"; }
});
"""


@dataclass
class Entry:
    """One scenario folder: its run outcome and its sweep, either may be missing."""

    name: str
    folder: Path
    outcome: Outcome | None = None
    sweep: SweepOutcome | None = None
    paper: str = ""
    problems: list[str] = field(default_factory=list)

    @property
    def status(self) -> str:
        if self.problems or (self.outcome and self.outcome.status == "ERROR"):
            return "ERROR"
        if (self.outcome and self.outcome.status == "FAIL") or (self.sweep and self.sweep.failed):
            return "FAIL"
        return "PASS"


def collect(out_root: Path) -> list[Entry]:
    """Every scenario folder under ``out_root`` with a ``checks.json`` or ``sweep.json``, by paper, name."""
    entries: dict[str, Entry] = {}
    for f in sorted(Path(out_root).glob("*/checks.json")) + sorted(Path(out_root).glob("*/sweep.json")):
        e = entries.setdefault(f.parent.name, Entry(f.parent.name, f.parent))
        try:
            if f.name == "checks.json":
                e.outcome = read_outcome(f)
                e.paper = e.outcome.paper
            else:
                e.sweep = read_sweep_outcome(f)
        except (ValueError, TypeError, json.JSONDecodeError) as exc:
            e.problems.append(f"{f.name} cannot be read: {exc}")
    return sorted(entries.values(), key=lambda e: (e.paper or "~", e.name))


def _esc(x: Any) -> str:
    return html.escape(str(x))


def _link(folder: Path, out_root: Path, rel: str) -> str:
    return Path(os.path.relpath(folder / rel, out_root)).as_posix()


def _checks_table(oc: Outcome) -> str:
    if not oc.checks:
        return '<p class="muted">No checks.</p>'
    rows = ["<table class=\"checks\"><tr><th>check</th><th>source</th><th>kind</th>"
            "<th>expected (analytic)</th><th>got (co-simulated)</th><th>tolerance</th><th>result</th></tr>"]
    for c in oc.checks:
        got = c["got"]
        got_s = f"{got:.9g}" if isinstance(got, float) else str(got)
        res = "PASS" if c["passed"] else "FAIL"
        rows.append(f"<tr class=\"check {res.lower()}\"><td>{_esc(c['name'])}</td>"
                    f"<td>{_esc(c.get('source', ''))}</td>"
                    f"<td>{_esc(c['kind'])}</td><td>{_esc(c['expected'])}</td><td>{_esc(got_s)}</td>"
                    f"<td>{_esc(c['tolerance'])}</td><td class=\"{res}\">{res}</td></tr>")
    rows.append("</table>")
    return "\n".join(rows)


def _figures(paths: list[str], folder: Path, out_root: Path) -> str:
    figs = []
    for p in paths:
        src = _link(folder, out_root, p)
        figs.append(f'<figure><img src="{_esc(src)}" alt="{_esc(p)}">'
                    f'<figcaption>{_esc(p)}</figcaption></figure>')
    return "\n".join(figs)


def _section(e: Entry, out_root: Path) -> str:
    x = [f'<section class="scenario" id="scenario-{_esc(e.name)}" data-scenario="{_esc(e.name)}" '
         f'data-status="{e.status}">',
         f'<h3>{_esc(e.name)} <span class="status {e.status}">{e.status}</span></h3>']
    for p in e.problems:
        x.append(f'<pre class="error">{_esc(p)}</pre>')
    oc = e.outcome
    if oc is not None:
        if oc.description:
            x.append(f"<p>{_esc(oc.description)}</p>")
        x.append(f'<p class="muted">file {_esc(oc.file)}; FMI {oc.fmi_version}; engine {_esc(oc.engine)}; '
                 f'{"co-simulated" if oc.simulated else "study only (no time run)"}; '
                 f'{oc.elapsed_s:.1f} s</p>')
        if oc.error:
            x.append(f'<pre class="error">{_esc(oc.error)}</pre>')
        x.append(_checks_table(oc))
        if oc.notes:
            x.append("<ul class=\"notes\">" + "".join(f"<li>{_esc(n)}</li>" for n in oc.notes) + "</ul>")
        pngs = [p for p in oc.plots if p.lower().endswith((".png", ".svg", ".jpg"))]
        x.append(_figures(pngs, e.folder, out_root))
        others = [p for p in oc.plots if p not in pngs] + list(oc.tables)
        if others:
            x.append("<p>Files: " + ", ".join(f'<a href="{_esc(_link(e.folder, out_root, t))}">{_esc(t)}</a>'
                                              for t in others) + "</p>")
    so = e.sweep
    if so is not None:
        x.append(f'<h4>Sweep ({_esc(so.mode)}): {so.points} runs, '
                 f'<span class="{"FAIL" if so.failed else "PASS"}">{so.failed} failed</span>, '
                 f'{so.elapsed_s:.1f} s</h4>')
        x.append(f"<p class=\"muted\">parameters {_esc(', '.join(so.parameters))}; metrics "
                 f"{_esc(', '.join(so.metrics))}</p>")
        for err in so.errors:
            x.append(f'<pre class="error">{_esc(err)}</pre>')
        x.append(_figures([f for f in so.files if f.endswith(".png")], e.folder, out_root))
        x.append("<p>Tables: " + ", ".join(f'<a href="{_esc(_link(e.folder, out_root, f))}">{_esc(f)}</a>'
                                           for f in so.files if not f.endswith(".png")) + "</p>")
    x.append("</section>")
    return "\n".join(x)


def write_report(out_root: Path, title: str = "frictionfmu results") -> Path:
    """Write ``out_root/index.html`` from what is under ``out_root``; returns its path."""
    out_root = Path(out_root)
    out_root.mkdir(parents=True, exist_ok=True)
    entries = collect(out_root)
    n_pass = sum(e.status == "PASS" for e in entries)
    n_checks = sum(len(e.outcome.checks) for e in entries if e.outcome)
    n_failed = sum(len(e.outcome.failed) for e in entries if e.outcome)
    body = [f"<h1>{_esc(title)}</h1>",
            '<div id="broken-banner"></div>',
            f'<p id="summary">{len(entries)} scenarios: {n_pass} pass, '
            f'{len(entries) - n_pass} fail or error; '
            f"{n_checks - n_failed} of {n_checks} checks pass.</p>"]
    body.append("<table id=\"overview\"><tr><th>scenario</th><th>paper</th><th>checks</th>"
                "<th>status</th></tr>")
    for e in entries:
        nc = len(e.outcome.checks) if e.outcome else 0
        nf = len(e.outcome.failed) if e.outcome else 0
        body.append(f'<tr><td><a href="#scenario-{_esc(e.name)}">{_esc(e.name)}</a></td>'
                    f'<td>{_esc(e.paper)}</td>'
                    f'<td>{nc - nf} / {nc}</td><td class="{e.status}">{e.status}</td></tr>')
    body.append("</table>")
    charts = sorted((out_root / "charts").glob("*.png"))
    papers: dict[str, list[Entry]] = {}
    for e in entries:
        papers.setdefault(e.paper or "other", []).append(e)
    for paper, es in papers.items():
        body.append(f'<h2 id="paper-{_esc(paper)}">{_esc(paper)}</h2>')
        body += [_section(e, out_root) for e in es]
    if charts:
        body.append('<h2 id="charts">Analytic charts</h2><section class="charts">')
        body.append(_figures([c.name for c in charts], out_root / "charts", out_root))
        body.append("</section>")
    page = ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>{_esc(title)}</title><style>{CSS}</style><script>{SCRIPT}</script></head>\n"
            f"<body data-scenarios=\"{len(entries)}\">\n" + "\n".join(body) + "\n</body></html>\n")
    path = out_root / "index.html"
    path.write_text(page)
    return path
