"""MkDocs hook: the docstrings' Sphinx roles (``:func:`name```, ``:class:`~pkg.Name```) become
links to the API pages, after the whole site is built (every page's anchors known).

mkdocstrings renders a role as the text ``:func:`` followed by ``<code>name</code>``. Here each
is replaced by a link to the object's anchor (mkdocstrings gives every documented object the
id of its full path): a full path links where it is documented; a short name links where
exactly one documented object ends with it; anything else stays code, without the role.
"""

from __future__ import annotations

import re
from pathlib import Path

ROLE = re.compile(r":(?:class|func|meth|attr|data|mod|obj|exc):<code>(~?)([\w.]+)(\(\))?</code>")
ANCHOR = re.compile(r'id="(handsynth(?:\.[\w]+)+)"')


def on_post_build(config, **kwargs) -> None:
    site = Path(config["site_dir"])
    pages = [p for p in site.rglob("*.html") if p.is_file()]
    where: dict[str, Path] = {}
    for page in pages:
        for ident in ANCHOR.findall(page.read_text(encoding="utf-8")):
            where.setdefault(ident, page)
    by_tail: dict[str, list[str]] = {}
    for ident in where:
        parts = ident.split(".")
        for k in range(1, len(parts)):
            by_tail.setdefault(".".join(parts[-k:]), []).append(ident)

    def resolve(name: str) -> str | None:
        if name in where:
            return name
        hits = by_tail.get(name.lstrip("."), [])
        return hits[0] if len(hits) == 1 else None

    for page in pages:
        text = page.read_text(encoding="utf-8")
        if ":<code>" not in text:
            continue

        def link(m: re.Match, page=page) -> str:
            tilde, name, call = m.group(1), m.group(2), m.group(3) or ""
            shown = (name.rsplit(".", 1)[-1] if tilde else name) + call
            target = resolve(name)
            if target is None:
                return f"<code>{shown}</code>"
            href = Path(_relative(where[target], page)).as_posix()
            return f'<a href="{href}#{target}"><code>{shown}</code></a>'

        page.write_text(ROLE.sub(link, text), encoding="utf-8")


def _relative(target: Path, page: Path) -> str:
    import os

    return os.path.relpath(target, page.parent)
