"""A small HTML reader for the report tests: images, the couplings table, external references."""

from __future__ import annotations

import html.parser
import json
import struct


class ReportPage(html.parser.HTMLParser):
    """Collects <img> sources, the couplings table cells (data-value), external references."""

    def __init__(self) -> None:
        super().__init__()
        self.imgs: list[str] = []
        self.rows: list[dict[str, str]] = []
        self.keys: list[str] = []
        self.external: list[str] = []
        self.scripts: list[dict[str, str]] = []
        self._in_table = False
        self._row: list[str] | None = None
        self._meta: list[str] = []
        self._in_meta = False

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        for k in ("src", "href"):
            v = a.get(k) or ""
            if v and not v.startswith(("data:", "#")):
                self.external.append(v)
        if tag == "link":
            self.external.append(str(a))
        if tag == "img":
            self.imgs.append(a["src"])
        if tag == "script":
            self.scripts.append(a)
            self._in_meta = a.get("id") == "cummins-metadata"
        if tag == "table" and a.get("id") == "couplings":
            self._in_table = True
        if self._in_table and tag == "th":
            self.keys.append(a["data-key"])
        if self._in_table and tag == "tr" and "data-coupling" in a:
            self._row = []
        if self._row is not None and tag == "td":
            self._row.append(a["data-value"])

    def handle_endtag(self, tag):
        if tag == "table":
            self._in_table = False
        if tag == "tr" and self._row is not None:
            self.rows.append(dict(zip(self.keys, self._row, strict=True)))
            self._row = None
        if tag == "script":
            self._in_meta = False

    def handle_data(self, data):
        if self._in_meta:
            self._meta.append(data)

    @property
    def metadata(self):
        return json.loads("".join(self._meta))


def parse_report(text: str) -> ReportPage:
    p = ReportPage()
    p.feed(text)
    return p


def png_size(data: bytes) -> tuple[int, int]:
    """Width, height of a PNG (signature and IHDR checked)."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG"
    length, kind = struct.unpack(">I4s", data[8:16])
    assert kind == b"IHDR" and length == 13
    return struct.unpack(">II", data[16:24])
