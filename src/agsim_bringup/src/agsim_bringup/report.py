"""A small document model written out as Markdown and as self-contained HTML (images linked relatively)."""
import html
import os


class Doc:
    def __init__(self, title):
        self.title = title
        self.blocks = []

    def h(self, level, text):
        self.blocks.append(("h", level, text))

    def p(self, text):
        self.blocks.append(("p", text))

    def bullets(self, items):
        self.blocks.append(("ul", list(items)))

    def table(self, header, rows):
        self.blocks.append(("table", list(header), [list(r) for r in rows]))

    def image(self, path, caption, width=None):
        self.blocks.append(("img", path, caption, width))

    def images(self, items):
        """A row of (path, caption) images."""
        self.blocks.append(("imgs", list(items)))

    def code(self, text):
        self.blocks.append(("code", text))

    # ------------------------------------------------------------------ markdown
    def markdown(self, base):
        rel = lambda p: os.path.relpath(p, base)  # noqa: E731
        out = [f"# {self.title}", ""]
        for b in self.blocks:
            kind = b[0]
            if kind == "h":
                out += ["#" * b[1] + " " + b[2], ""]
            elif kind == "p":
                out += [b[1], ""]
            elif kind == "ul":
                out += [f"- {x}" for x in b[1]] + [""]
            elif kind == "table":
                out.append("| " + " | ".join(_md_cell(c) for c in b[1]) + " |")
                out.append("|" + "|".join("---" for _ in b[1]) + "|")
                out += ["| " + " | ".join(_md_cell(c) for c in r) + " |" for r in b[2]]
                out.append("")
            elif kind == "img":
                out += [f"![{b[2]}]({rel(b[1])})", "", f"*{b[2]}*", ""]
            elif kind == "imgs":
                for path, cap in b[1]:
                    out += [f"![{cap}]({rel(path)})", f"*{cap}*", ""]
            elif kind == "code":
                out += ["```", b[1], "```", ""]
        return "\n".join(out)

    # ------------------------------------------------------------------ html
    def html(self, base):
        e = html.escape
        rel = lambda p: e(os.path.relpath(p, base))  # noqa: E731
        out = ["<!DOCTYPE html>", "<html><head><meta charset='utf-8'>", f"<title>{e(self.title)}</title>",
               "<style>body{font-family:sans-serif;max-width:1300px;margin:auto;padding:1em;color:#222}"
               "table{border-collapse:collapse;margin:0.6em 0}td,th{border:1px solid #bbb;padding:3px 7px;"
               "font-size:0.92em;vertical-align:top}th{background:#eee}img{max-width:100%;border:1px solid #ddd}"
               "figure{display:inline-block;margin:0.4em;vertical-align:top}figcaption{font-size:0.85em;color:#555}"
               ".ok{color:#070}.bad{color:#b00}.warn{color:#a60}pre{background:#f4f4f4;padding:0.5em;"
               "overflow-x:auto}</style>", "</head><body>", f"<h1>{e(self.title)}</h1>"]
        for b in self.blocks:
            kind = b[0]
            if kind == "h":
                out.append(f"<h{b[1]}>{e(b[2])}</h{b[1]}>")
            elif kind == "p":
                out.append(f"<p>{_inline(b[1])}</p>")
            elif kind == "ul":
                out.append("<ul>" + "".join(f"<li>{_inline(x)}</li>" for x in b[1]) + "</ul>")
            elif kind == "table":
                out.append("<table><tr>" + "".join(f"<th>{_inline(str(c))}</th>" for c in b[1]) + "</tr>")
                for r in b[2]:
                    out.append("<tr>" + "".join(f"<td>{_cell(c)}</td>" for c in r) + "</tr>")
                out.append("</table>")
            elif kind == "img":
                w = f" width='{b[3]}'" if b[3] else ""
                out.append(f"<figure><img src='{rel(b[1])}'{w} alt='{e(b[2])}'><figcaption>{e(b[2])}"
                           "</figcaption></figure>")
            elif kind == "imgs":
                out.append("<div>" + "".join(
                    f"<figure><img src='{rel(p)}' width='620' alt='{e(c)}'><figcaption>{e(c)}</figcaption></figure>"
                    for p, c in b[1]) + "</div>")
            elif kind == "code":
                out.append(f"<pre>{e(b[1])}</pre>")
        out.append("</body></html>")
        return "\n".join(out)

    def write(self, md_path, html_path):
        base = os.path.dirname(os.path.abspath(md_path))
        with open(md_path, "w", encoding="utf-8") as f:
            f.write(self.markdown(base))
        with open(html_path, "w", encoding="utf-8") as f:
            f.write(self.html(os.path.dirname(os.path.abspath(html_path))))


def _md_cell(c):
    return str(c).replace("|", "\\|").replace("\n", " ")


def _inline(text):
    """Escape, then **bold** and `code` like Markdown."""
    import re
    s = html.escape(str(text))
    s = re.sub(r"\*\*(.+?)\*\*", r"<b>\1</b>", s)
    s = re.sub(r"`(.+?)`", r"<code>\1</code>", s)
    return s


def _cell(c):
    s = _inline(c)
    low = str(c).lower()
    if low.startswith("reproduced") or low.startswith("yes") or low.startswith("pass") or low.startswith("met"):
        return f"<span class='ok'>{s}</span>"
    if low.startswith("failed") or low.startswith("no ") or low == "no" or low.startswith("fail") or \
            low.startswith("not met"):
        return f"<span class='bad'>{s}</span>"
    if low.startswith("differs") or low.startswith("partly"):
        return f"<span class='warn'>{s}</span>"
    return s


def fmt(v, unit="", scale=1.0, digits=3):
    """Number to text ('n/a' for None/nan), scaled (e.g. 1e3 for mm)."""
    try:
        x = float(v) * scale
    except (TypeError, ValueError):
        return "n/a"
    if x != x:
        return "n/a"
    s = f"{x:.{digits}g}" if abs(x) < 10 ** digits else f"{x:.0f}"
    return f"{s} {unit}".strip()
