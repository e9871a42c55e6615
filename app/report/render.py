"""report.md and a self-contained report.html (figures embedded, no external files)."""
from __future__ import annotations

import base64
import html
from pathlib import Path

INTRO = ("How close the simulator comes to the real BHG-6, number by number. Labels: **reproduced** (an "
         "independent measurement within the stated band), **not reproduced** (an independent measurement "
         "outside it), **calibrated** (a model constant was tuned to this number), **model check** (the "
         "comparison is circular).")


def _fmt(value) -> str:
    if value is None:
        return "-"
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def _task_rows(report: dict) -> list[list[str]]:
    rows = []
    for task, s in report["tasks"].items():
        rows.append([task, f"{s['successes']}/{s['trials']}", f"{100 * s['success_rate']:.0f}%",
                     f"{100 * s['ci95_low']:.0f}-{100 * s['ci95_high']:.0f}%", f"{s['median_wall_time_s']:.1f} s",
                     ", ".join(f"{k} {v}" for k, v in s["statuses"].items() if v)])
    return rows


def _header(report: dict) -> str:
    kind = "quick" if report["quick"] else "full"
    return (f"{kind} report, {report['seeds_per_task']} seeds a task, backend {report['backend']}, "
            f"PyBullet {report['engine']}; ran in {report['run_time_s'] / 60:.1f} min")


def write_markdown(report: dict, path: Path) -> None:
    lines = ["# BHG-6 simulator against the paper", "", _header(report), "", INTRO, "",
             "| quantity | paper | ours | label | band | how | note |", "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in report["paper_rows"]:
        lines.append(f"| {r['quantity']} | {_fmt(r['paper'])} | {_fmt(r['ours'])} | **{r['label']}** | "
                     f"{_fmt(r['band'])} | `{r['command']}` | {r['note']} |")
    lines += ["", "## Tasks", "", "| task | successes | rate | 95% interval | median wall time | statuses |",
              "| --- | --- | --- | --- | --- | --- |"]
    lines += ["| " + " | ".join(row) + " |" for row in _task_rows(report)]
    lines += ["", "## Experiments", ""]
    for name, text in report["experiments"].items():
        lines += [f"### {name}", "", "```", text, "```", ""]
        if name in report["figures"]:
            lines += [f"![{name}]({report['figures'][name]})", ""]
    if "fig13_tolerance_per_angle" in report["figures"]:
        lines += ["### Fig. 13 in the paper's form", "", f"![Fig. 13]({report['figures']['fig13_tolerance_per_angle']})", ""]
    path.write_text("\n".join(lines) + "\n")


STYLE = ("body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222;line-height:1.4}"
         "table{border-collapse:collapse;margin:1em 0;font-size:14px}td,th{border:1px solid #ccc;padding:4px 8px;"
         "vertical-align:top;text-align:left}th{background:#f2f2f2}img{max-width:100%;border:1px solid #ddd}"
         "pre{background:#f7f7f7;padding:8px;white-space:pre-wrap;font-size:13px}.reproduced{background:#dff3df}"
         ".not-reproduced{background:#f8dcdc}.calibrated{background:#fff2cc}.model-check{background:#e6e6e6}")


def write_html(report: dict, folder: Path, path: Path) -> None:
    e = html.escape
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>BHG-6 simulator against the paper</title>"
             f"<style>{STYLE}</style></head><body><h1>BHG-6 simulator against the paper</h1>",
             f"<p>{e(_header(report))}</p><p>{e(INTRO).replace('**', '')}</p>",
             "<table><tr><th>quantity</th><th>paper</th><th>ours</th><th>label</th><th>band</th><th>how</th>"
             "<th>note</th></tr>"]
    for r in report["paper_rows"]:
        css = r["label"].replace(" ", "-")
        parts.append(f"<tr><td>{e(r['quantity'])}</td><td>{e(_fmt(r['paper']))}</td><td>{e(_fmt(r['ours']))}</td>"
                     f"<td class='{css}'><b>{e(r['label'])}</b></td><td>{e(_fmt(r['band']))}</td>"
                     f"<td><code>{e(r['command'])}</code></td><td>{e(r['note'])}</td></tr>")
    parts.append("</table><h2>Tasks</h2><table><tr><th>task</th><th>successes</th><th>rate</th>"
                 "<th>95% interval</th><th>median wall time</th><th>statuses</th></tr>")
    parts += ["<tr>" + "".join(f"<td>{e(c)}</td>" for c in row) + "</tr>" for row in _task_rows(report)]
    parts.append("</table><h2>Experiments</h2>")
    figures = dict(report["figures"])
    for name, text in report["experiments"].items():
        parts.append(f"<h3>{e(name)}</h3><pre>{e(text)}</pre>")
        if name in figures:
            parts.append(_image(folder / figures[name], name))
    if "fig13_tolerance_per_angle" in figures:
        parts.append("<h3>Fig. 13 in the paper's form</h3>" + _image(folder / figures["fig13_tolerance_per_angle"],
                                                                     "Fig. 13"))
    parts.append("</body></html>")
    path.write_text("\n".join(parts))


def _image(path: Path, alt: str) -> str:
    data = base64.b64encode(path.read_bytes()).decode()
    return f"<p><img alt='{html.escape(alt)}' src='data:image/png;base64,{data}'></p>"
