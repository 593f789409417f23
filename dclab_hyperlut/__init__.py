"""dclab-hyperlut: hyperelastic Young's-modulus look-up tables for RT-DC

Importing the package registers the tables in lut_data/ with dclab, so
that ``ds.config["calculation"]["emodulus lut"] = "<identifier>"`` makes
dclab's own ``ds["emodulus"]`` use them.
"""
from ._source_tree import sibling_path as _sibling_path
__path__ += _sibling_path(__path__[0])  # noqa: F821 (lut_data/, solver/)

from ._version import __version__  # noqa: F401,E402
from .catalog import (available_tables, default_lut, load_table,  # noqa
                      register_with_dclab)
from .compute import get_emodulus  # noqa: F401
from .dataset import emodulus  # noqa: F401
from .errors import (DatasetError, ExtrapolationWarning,  # noqa: F401
                     HyperLUTWarning, LUTError, LUTFormatError,
                     TemperatureOutOfRangeWarning,
                     YoungsModulusLookupTableExceededWarning)
from .table import Fluid, LookupTable  # noqa: F401
from .viscosity import PowerLaw, get_viscosity  # noqa: F401

register_with_dclab()
