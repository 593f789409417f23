"""dclab plugin-feature recipe: dclab-hyperlut's record quantities

Load this file in DCscope (Preferences, "Plugin features", "Load plugin
feature") or with ``dclab.load_plugin_feature(path)``; its path is
``dclab_hyperlut.dclab_features.RECIPE``. Importing it imports
dclab_hyperlut, which registers its lookup tables with dclab, so that
they can be chosen as ``[calculation] emodulus lut``; the features
(``lut_volume``, ``lut_inert_ratio``, ``lut_strain_along``, ...: those
of ``dclab_hyperlut.dclab_features.FEATURES`` that do not depend on the
medium) exist for channel measurements. The stresses are in
``dclab_hyperlut_stresses.py`` beside this file.
"""
from dclab_hyperlut import dclab_features

# dclab makes the features anew from this file
info = dclab_features.recipe(__file__)
