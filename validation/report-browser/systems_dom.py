"""Reads the DOM Chromium built from the page of `fpz systems` (stdin) and checks the panels,
their three series, the load–CMOD chart and the verdict table (see systems.sh). Exit 0 / 1."""

import sys
from html.parser import HTMLParser


class Page(HTMLParser):
    def __init__(self):
        super().__init__()
        self.figures = {}  # figure id -> list of (tag, attrs) inside it
        self.current = None
        self.tables = {}  # table id -> number of <tr>
        self.table = None

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if tag == "figure":
            self.current = a.get("id", "")
            self.figures[self.current] = []
        elif self.current is not None:
            self.figures[self.current].append((tag, a))
        if tag == "table":
            self.table = a.get("id", "")
            self.tables[self.table] = 0
        elif tag == "tr" and self.table is not None:
            self.tables[self.table] += 1

    def handle_endtag(self, tag):
        if tag == "figure":
            self.current = None
        elif tag == "table":
            self.table = None


def series(elements):
    """Per colour: (line paths with ≥ 2 points, circles)."""
    out = {}
    for tag, a in elements:
        colour = a.get("stroke")
        if tag == "path" and a.get("fill") == "none" and colour:
            if a.get("d", "").count("L") >= 1:
                out.setdefault(colour, [0, 0])[0] += 1
        elif tag == "circle" and colour:
            out.setdefault(colour, [0, 0])[1] += 1
    return out


def main():
    page = Page()
    page.feed(sys.stdin.read())
    failures = []
    panels = sorted(k for k in page.figures if k.startswith("panel-y"))
    print(f"panels: {panels}")
    if len(panels) != 4:
        failures.append(f"{len(panels)} panels, expected 4")
    for p in panels:
        els = page.figures[p]
        if sum(1 for t, _ in els if t == "svg") != 1:
            failures.append(f"{p}: not one inline <svg>")
        s = series(els)
        lines = [c for c, (n, _) in s.items() if n >= 1]
        dots = [c for c, (_, n) in s.items() if n >= 2]  # legend sample + ≥ 1 point
        print(f"{p}: colours {s}")
        if len(lines) != 1 or len([c for c in dots if c not in lines]) != 2:
            failures.append(f"{p}: expected one line series and two point series, got {s}")
    if "load-cmod" not in page.figures or not series(page.figures["load-cmod"]):
        failures.append("no load–CMOD chart with a drawn series")
    rows = page.tables.get("verdicts", 0)
    print(f"verdict table rows: {rows}; tables: {page.tables}")
    if rows != 6:  # the header and five verdicts
        failures.append(f"verdict table: {rows} rows, expected 6")
    for f in failures:
        print(f"systems.sh: FAIL — {f}", file=sys.stderr)
    if not failures:
        print("systems.sh: OK — four panels of three series, the load–CMOD chart, the verdicts")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
