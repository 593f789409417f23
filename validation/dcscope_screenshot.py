"""What a DCscope user sees with dclab-hyperlut's recipe loaded
(headless): the LUT choice, our plugin features, and a screenshot of the
analysis view's dataset tab

Usage (DCscope from PyPI in a venv of its own, with this package)::

    python -m venv /tmp/dcs && /tmp/dcs/bin/pip install dcscope -e .
    /tmp/dcs/bin/python validation/dcscope_screenshot.py M001.rtdc \\
        docs/figures/dcscope-dataset-tab.png

DCscope's settings and extension store go to a temporary home.
"""
from __future__ import annotations

import os
import pathlib
import sys
import tempfile
import warnings

import numpy as np

RECIPE = (pathlib.Path(__file__).resolve().parents[1] / "dclab_hyperlut"
          / "recipes" / "dclab_hyperlut_features.py")


def main() -> None:
    rtdc, png = sys.argv[1], sys.argv[2]
    os.environ["QT_QPA_PLATFORM"] = "offscreen"
    home = tempfile.mkdtemp()
    for key in ("HOME", "XDG_DATA_HOME", "XDG_CONFIG_HOME"):
        os.environ[key] = home
    from PyQt6 import QtCore, QtWidgets
    app = QtWidgets.QApplication(sys.argv[:1])
    QtCore.QCoreApplication.setOrganizationName("dclab-hyperlut-check")
    from dcscope.gui.main import DCscope
    mw = DCscope()
    mw.resize(1400, 900)
    # as "Preferences > Extensions > Load extension" does
    mw.extensions.import_extension_from_path(RECIPE)
    mw.add_dataslot(paths=[rtdc])
    app.processEvents()
    slot = mw.widget_ana_view.ui.widget_slot
    slot.update_content()
    lut = slot.ui.comboBox_lut
    print("DCscope's LUT choice:",
          ", ".join(lut.itemText(i) for i in range(lut.count())))
    from dclab.features.emodulus.load import EXTERNAL_LUTS
    print("tables registered with dclab:", ", ".join(sorted(EXTERNAL_LUTS)))
    ds = mw.pipeline.slots[0].get_dataset()
    ours = sorted(f for f in ds.features if f.startswith("lut_"))
    print("plugin features of the dataset:", ", ".join(ours))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        values = ds["lut_inert_ratio"]
    print(f"lut_inert_ratio: {np.isfinite(values).sum()} of {len(ds)} "
          "events finite")
    view = mw.widget_ana_view
    tabs = view.findChild(QtWidgets.QTabWidget)
    for i in range(tabs.count()):
        if tabs.tabText(i) == "Dataset":
            tabs.setCurrentIndex(i)
    mw.show()
    app.processEvents()
    view.grab().save(png)
    print("wrote", png)
    mw.close()


if __name__ == "__main__":
    main()
