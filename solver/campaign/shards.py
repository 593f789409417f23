"""The shards: one JSON-lines file per running task, merged into the store by the campaign's parent
"""
from __future__ import annotations

import contextlib
import json
import os
import pathlib


def shard_dir(store_path: str | os.PathLike) -> pathlib.Path:
    """Folder of the shards of a store's running tasks"""
    path = pathlib.Path(store_path)
    return path.with_name(path.name + ".shards")


class Shards:
    """The parent's reader of the shards: new complete lines only"""

    def __init__(self, folder: pathlib.Path):
        self.folder = folder
        self.offsets: dict[pathlib.Path, int] = {}

    def read(self, path: pathlib.Path) -> list[dict]:
        offset = self.offsets.get(path, 0)
        try:
            with open(path, "rb") as fd:
                fd.seek(offset)
                data = fd.read()
        except FileNotFoundError:
            return []
        end = data.rfind(b"\n") + 1  # a partial last line waits
        self.offsets[path] = offset + end
        out = []
        for line in data[:end].splitlines():
            try:
                out.append(json.loads(line))
            except json.JSONDecodeError:
                pass  # a line cut by a killed writer
        return out

    def read_all(self) -> list[dict]:
        return [rec for path in sorted(self.folder.glob("*.jsonl"))
                for rec in self.read(path)]

    def remove(self, path: pathlib.Path) -> None:
        path.unlink(missing_ok=True)
        self.offsets.pop(path, None)

    def clear(self) -> None:
        """Remove every shard and the folder"""
        for path in list(self.folder.glob("*.jsonl")):
            self.remove(path)
        with contextlib.suppress(OSError):
            self.folder.rmdir()
