"""Batch conversion of .rtdc files: the Young's modulus stored with each

For each measurement, an output file ``<stem>_hyperlut.rtdc`` holds the
feature ``emodulus``, the input's metadata, a file basin pointing to the
input (so every other feature stays reachable; or copies of the input's
features with ``copy_features``), a JSON log ``dclab-hyperlut`` and a
warnings log ``dclab-hyperlut-warnings``.

What makes it safe, module by module:

- :mod:`.outputs`: output names (two inputs that would write the same
  output are a conflict before any work), short hidden temporary files,
  a lock per output held while it is checked, written and renamed;
- :mod:`.fingerprint`: what an output's result depends on (the features
  and metadata read, the table, the settings), stored in the output and
  compared before a file is skipped;
- :mod:`.file`: one conversion (read-only input, free space checked,
  temporary file renamed when complete);
- :mod:`.workers`: worker processes that start once, keep the table,
  die with the parent and stop on SIGINT, SIGTERM or SIGHUP to it; a
  worker that crashes fails its file only;
- :mod:`.batch`: :func:`convert`, the whole run and its summary.
"""
from .batch import convert  # noqa: F401
from .file import convert_file  # noqa: F401
from .outputs import (OUTPUT_SUFFIX, TEMP_SUFFIX, find_inputs,  # noqa: F401
                      temporary_path)
from .results import (ConversionInterrupted, ConversionSummary,  # noqa: F401
                      FileResult)
from .settings import ConvertSettings  # noqa: F401
