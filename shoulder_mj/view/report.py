"""A one-page HTML report of a run (issue 15): its settings, its summary as a table, its figures
and links to every file it wrote. The page refers to the files beside it (relative links), so
the folder stays self-contained."""

from __future__ import annotations

import html
import json
from pathlib import Path

REPORT_FILE = "report.html"


def write_report(out: str | Path, title: str, settings: dict, summary: dict,
                 files: dict[str, Path]) -> Path:
    """Write `out`/report.html; `files` are the run's outputs (figures are the .png among
    them, shown in the page; an animated view.html is linked first)."""
    out = Path(out)
    rows = "".join(f"<tr><th>{html.escape(str(k))}</th><td>{_cell(v)}</td></tr>"
                   for k, v in summary.items())
    options = "".join(f"<tr><th>{html.escape(str(k))}</th><td>{_cell(v)}</td></tr>"
                      for k, v in settings.items())
    paths = sorted({Path(p) for p in files.values()}, key=lambda p: (p.suffix != ".html", p.name))
    links = "".join(f'<li><a href="{html.escape(_relative(p, out))}">'
                    f"{html.escape(_relative(p, out))}</a></li>" for p in paths)
    figures = "".join(f'<figure><img src="{html.escape(_relative(p, out))}" '
                      f'alt="{html.escape(p.stem)}"><figcaption>{html.escape(p.name)}'
                      "</figcaption></figure>" for p in paths if p.suffix == ".png")
    page = f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{html.escape(title)}</title><style>
body {{font: 15px/1.4 sans-serif; margin: 2em auto; max-width: 1100px; padding: 0 1em}}
table {{border-collapse: collapse; margin-bottom: 1.5em}}
th, td {{border-bottom: 1px solid #ddd; padding: 3px 10px; text-align: left}}
th {{font-weight: 600; color: #333}} img {{max-width: 100%; border: 1px solid #eee}}
figure {{margin: 1.5em 0}} figcaption {{color: #666; font-size: 13px}}
</style></head><body>
<h1>{html.escape(title)}</h1>
<h2>Settings</h2><table>{options}</table>
<h2>Summary</h2><table>{rows}</table>
<h2>Figures</h2>{figures or "<p>none (--no-plots)</p>"}
<h2>Files</h2><ul>{links}</ul>
<p style="color:#888">written by shoulder_mj</p>
</body></html>
"""
    path = out / REPORT_FILE
    path.write_text(page, encoding="utf-8")
    return path


def _cell(value) -> str:
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, (dict, list, tuple)):
        return f"<code>{html.escape(json.dumps(value))}</code>"
    return html.escape(str(value))


def _relative(path: Path, folder: Path) -> str:
    try:
        return str(Path(path).resolve().relative_to(folder.resolve()))
    except ValueError:
        return str(path)
