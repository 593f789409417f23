"""dclab plugin-feature recipe: dclab-hyperlut's surface stresses

Load this file in DCscope (Preferences, "Plugin features", "Load plugin
feature") or with ``dclab.load_plugin_feature(path)``; its path is
``dclab_hyperlut.dclab_features.STRESS_RECIPE``. The features
``lut_peak_pressure`` and ``lut_peak_shear`` [Pa] (the fluid's largest
surface pressure above its mean and largest shear stress on the cell)
are scaled to the measurement's channel, flow rate and medium viscosity
like the Young's modulus, and need what dclab's ``emodulus`` needs: the
``[calculation]`` medium (and viscosity model) and a temperature.
"""
from dclab_hyperlut import dclab_features

# dclab makes the features anew from this file
info = dclab_features.recipe(__file__)
