"""The output's logs: lines of at most 100 bytes (dclab-verify-dataset's
limit counts the UTF-8 bytes of a line)"""
from __future__ import annotations

import json
import textwrap

#: Longest line of a log [bytes of UTF-8]
LOG_LINE_LENGTH = 100

#: Name of the JSON log (the warnings log adds "-warnings")
LOG_NAME = "dclab-hyperlut"


def _length(line: str) -> int:
    return len(line.encode("utf-8"))


def wrap_lines(lines: list[str]) -> list[str]:
    """`lines` wrapped so that none is longer than LOG_LINE_LENGTH bytes"""
    out = []
    for line in lines:
        width = LOG_LINE_LENGTH
        while True:
            parts = textwrap.wrap(line, width, break_long_words=True,
                                  break_on_hyphens=False) or [""]
            if all(_length(p) <= LOG_LINE_LENGTH for p in parts):
                break
            width -= 5  # multi-byte characters: narrower
        out += parts
    return out


def json_log(record: dict) -> list[str]:
    """`record` as indented JSON, every line at most LOG_LINE_LENGTH bytes
    (over-long strings, e.g. paths, are shortened from the left)"""
    def dump(obj) -> list[str]:
        return json.dumps(obj, indent=1, sort_keys=True).splitlines()

    lines = dump(record)
    if max(_length(ln) for ln in lines) <= LOG_LINE_LENGTH:
        return lines

    def shorten(obj):
        if isinstance(obj, dict):
            return {k: shorten(v) for k, v in obj.items()}
        if isinstance(obj, list):
            return [shorten(v) for v in obj]
        if isinstance(obj, str):
            keep = LOG_LINE_LENGTH - 45
            while _length(json.dumps(obj)) > keep + 2 and len(obj) > 3:
                obj = "..." + obj[-(len(obj) - 4):]
        return obj
    return dump(shorten(record))
