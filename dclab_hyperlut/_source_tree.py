"""The package run from its source tree (the repository's root on sys.path)

The installed package holds ``lut_data`` and ``solver`` as subpackages;
in the repository they are the folders ``lut_data/`` and ``solver/``
beside ``dclab_hyperlut/`` (pyproject.toml maps them). When Python finds
``dclab_hyperlut`` in the repository itself (``python -c "import
dclab_hyperlut"`` from its root, after ``pip install .`` or ``-e .``),
the root is added to the package's search path, so that those two
subpackages are found there.
"""
from __future__ import annotations

import pathlib

#: Subpackages that live beside the package folder in the repository
SIBLINGS = ("lut_data", "solver")


def sibling_path(package_dir: str | pathlib.Path) -> list[str]:
    """The repository root when `package_dir` is the source tree's
    ``dclab_hyperlut/`` (its siblings present, not inside it), else []"""
    here = pathlib.Path(package_dir).resolve()
    root = here.parent
    if all(not (here / name).is_dir()
           and (root / name / "__init__.py").is_file()
           for name in SIBLINGS):
        return [str(root)]
    return []
