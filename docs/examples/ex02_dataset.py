"""Young's modulus of a whole measurement, and through dclab itself

Writes the synthetic example measurement, computes the modulus with
``dclab_hyperlut.emodulus(ds)`` (settings from the file) and with dclab's
own ancillary feature ``ds["emodulus"]`` configured the usual way.
"""
import pathlib
import tempfile

import dclab
import numpy as np

import dclab_hyperlut
from dclab_hyperlut.example import write_example_rtdc

tmp = tempfile.TemporaryDirectory()
path = write_example_rtdc(pathlib.Path(tmp.name) / "example.rtdc", size=2000)

with dclab.new_dataset(path) as ds:
    E_ours = dclab_hyperlut.emodulus(ds, lut_data="HE-3D-FEM-22",
                                     visc_model="buyukurganci-2022")
    ds.config["calculation"] = {
        "emodulus lut": "HE-3D-FEM-22",
        "emodulus medium": ds.config["setup"]["medium"],
        "emodulus viscosity model": "buyukurganci-2022"}
    E_dclab = np.asarray(ds["emodulus"])
tmp.cleanup()

inside = np.isfinite(E_ours)
max_rel_diff = float(np.max(np.abs(E_ours[inside] / E_dclab[inside] - 1)))

if __name__ == "__main__":
    print(f"{inside.mean():.1%} of the events inside the table, median "
          f"E = {np.median(E_ours[inside]):.3f} kPa; largest relative "
          f"difference to dclab {max_rel_diff:.1e}")
