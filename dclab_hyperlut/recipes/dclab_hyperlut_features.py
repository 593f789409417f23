"""dclab plugin-feature recipe: dclab-hyperlut's record quantities

Load this file in DCscope (Preferences, "Plugin features", "Load plugin
feature") or with ``dclab.load_plugin_feature(path)``; its path is
``dclab_hyperlut.dclab_features.RECIPE``. Importing it imports
dclab_hyperlut, which registers its lookup tables with dclab, so that
they can be chosen as ``[calculation] emodulus lut``; the features
(``dclab_hyperlut.dclab_features.FEATURES``: ``lut_volume``,
``lut_inert_ratio``, ``lut_strain_along``, ...) exist for datasets whose
table carries them.
"""
from dclab_hyperlut import dclab_features

# dclab makes the features anew from this file
dclab_features.unregister()
info = dclab_features.recipe_info()
