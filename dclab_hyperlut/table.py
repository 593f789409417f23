"""Look-up tables: metadata, scattered records and their regular grids

One class, :class:`LookupTable`, holds every table this package uses:
dclab's text tables (built-in identifiers, registered identifiers, any
file in dclab's format) and this project's own HDF5 tables in lut_data/.
"""
from __future__ import annotations

import copy
from dataclasses import dataclass, field
import datetime
import hashlib
import json
import pathlib
import threading
from typing import TYPE_CHECKING, Any, Literal, Mapping

import h5py
import numpy as np
import numpy.typing as npt

from ._version import __version__
from .errors import LUTError, LUTFormatError
from .grid import DEFAULT_SHAPE, RegularGrid
from .grid_cache import cached_grid
from .quantities import UNITS

if TYPE_CHECKING:
    import pandas as pd

Geometry = Literal["cylinder", "square"]
Material = Literal["neo-hookean", "linear-elastic"]
Source = Literal["lut_data", "user", "dclab", "file"]

#: Identifier of our HDF5 format (root attribute "format")
HDF5_FORMAT = "dclab-hyperlut lookup table"
HDF5_FORMAT_VERSION = 1


#: Abscissa features a table can be looked up with
ABSCISSAE = ("area_um", "volume")

#: dclab "dimensionality" <-> geometry
_DIMENSIONALITY = {"2Daxis": "cylinder", "3D": "square"}


@dataclass(frozen=True)
class Fluid:
    """Fluid a table was computed with

    Parameters
    ----------
    model
        "newtonian" or "power-law"
    viscosity
        Newtonian viscosity [mPa s] (None for a power law)
    m
        Power-law consistency [Pa s^n]
    n
        Power-law flow behaviour index [-]
    """
    model: Literal["newtonian", "power-law"]
    viscosity: float | None = None
    m: float | None = None
    n: float | None = None

    @classmethod
    def from_meta(cls, meta, power_law: bool, viscosity_key: str
                  ) -> "Fluid":
        """From metadata with dclab's power-law keys

        Parameters
        ----------
        meta
            Mapping with "fluid_consistency_coefficient" [Pa s^n] and
            "fluid_flow_behaviour_index" (power law) or `viscosity_key`
            [mPa s] (Newtonian)
        power_law
            Whether the fluid is a power law
        viscosity_key
            Key of the Newtonian viscosity
        """
        if power_law:
            return cls("power-law",
                       m=float(meta["fluid_consistency_coefficient"]),
                       n=float(meta["fluid_flow_behaviour_index"]))
        return cls("newtonian", viscosity=float(meta[viscosity_key]))

    def describe(self) -> str:
        if self.model == "power-law":
            return f"power law m={self.m:g} Pa s^n, n={self.n:g}"
        return f"newtonian {self.viscosity:g} mPa s"


@dataclass(eq=False)
class LookupTable:
    """A Young's-modulus look-up table

    Parameters
    ----------
    identifier
        Unique name of the table
    records
        Scattered records, one row per simulation (or interpolated
        between simulations, see the provenance), with at
        least the columns ``area_um`` [µm²] (or ``volume`` [µm³]),
        ``deform`` [-] and ``emodulus`` [kPa]; a pandas DataFrame, or a
        mapping of column names to arrays, of which the DataFrame is
        made on first use of :attr:`records` (pandas is not imported
        before: a lookup needs only the columns)
    geometry
        "cylinder" (axisymmetric, equivalent radius 1.094 W/2) or
        "square"
    channel_width
        Reference channel width [µm]
    flow_rate
        Reference flow rate [µL/s]
    fluid
        The fluid of the simulations
    reference_viscosity
        Apparent viscosity [mPa s] used for Mietke scaling (dclab's
        ``fluid_viscosity``)
    material
        "neo-hookean" or "linear-elastic"
    provenance
        Free-form provenance: software, version, resolution, date,
        authors, publication, ...
    source
        Where the table comes from: "lut_data" (shipped), "user" (the
        user's tables folder), "dclab" or "file"
    path
        File the table was read from, if any
    meta
        The complete metadata dictionary (dclab's keys)
    """
    identifier: str
    records: pd.DataFrame | Mapping[str, npt.ArrayLike]
    geometry: Geometry
    channel_width: float
    flow_rate: float
    fluid: Fluid
    reference_viscosity: float
    material: Material
    provenance: dict = field(default_factory=dict)
    source: Source = "file"
    path: pathlib.Path | None = None
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        self._columns: dict[str, npt.NDArray] | None = None
        if isinstance(self.records, Mapping):
            self._columns = {str(k): np.asarray(v, dtype=float)
                             for k, v in self.records.items()}
            del self.__dict__["records"]  # made by __getattr__
        self._grids: dict[tuple, RegularGrid] = {}
        self._lock = threading.Lock()
        self.validate()

    def __getattr__(self, name: str):
        # only called for attributes not found: the lazy records
        columns = self.__dict__.get("_columns")
        if name == "records" and columns is not None:
            import pandas as pd
            frame = pd.DataFrame(columns)
            self.__dict__["records"] = frame
            return frame
        raise AttributeError(f"{type(self).__name__!r} object has no "
                             f"attribute {name!r}")

    def __repr__(self) -> str:
        return (f"<LookupTable {self.identifier!r} {self.geometry}, "
                f"{self.size} records, {self.source}>")

    # --- validation ---------------------------------------------------
    def validate(self) -> None:
        """Raise :class:`LUTFormatError` for an inconsistent table"""
        name = f"Table '{self.identifier}'"
        if not isinstance(self.identifier, str) or not self.identifier:
            raise LUTFormatError("A table needs a non-empty identifier!")
        if self.geometry not in ("cylinder", "square"):
            raise LUTFormatError(f"{name}: unknown geometry "
                                 f"{self.geometry!r}!")
        if self.material not in ("neo-hookean", "linear-elastic"):
            raise LUTFormatError(f"{name}: unknown material "
                                 f"{self.material!r}!")
        for key in ("channel_width", "flow_rate", "reference_viscosity"):
            value = getattr(self, key)
            if not (isinstance(value, (int, float, np.floating))
                    and np.isfinite(value) and value > 0):
                raise LUTFormatError(f"{name}: `{key}` must be a positive "
                                     f"number, got {value!r}!")
        missing = {"deform", "emodulus"} - set(self.columns)
        if missing or not set(ABSCISSAE) & set(self.columns):
            raise LUTFormatError(f"{name}: records need the columns "
                                 "deform, emodulus and area_um or volume!")
        if self.size < 3:
            raise LUTFormatError(f"{name}: needs at least 3 records!")

    # --- properties ---------------------------------------------------
    @property
    def columns(self) -> list[str]:
        """Names of the records' columns"""
        if "records" in self.__dict__:
            return [str(c) for c in self.records.columns]
        return list(self._columns)

    @property
    def size(self) -> int:
        """Number of records"""
        if "records" in self.__dict__:
            return len(self.records)
        return len(next(iter(self._columns.values()), ()))

    @property
    def abscissae(self) -> tuple[str, ...]:
        """Features the table can be looked up with (area_um, volume)"""
        return tuple(f for f in ABSCISSAE if f in self.columns
                     and np.all(np.isfinite(self.column(f))))

    def column(self, name: str) -> npt.NDArray:
        """Records of one column as a contiguous float64 array"""
        if "records" in self.__dict__:
            return np.ascontiguousarray(self.records[name], dtype=float)
        return np.ascontiguousarray(self._columns[name])

    def grid(self, abscissa: str = "area_um",
             shape: tuple[int, int] = DEFAULT_SHAPE,
             quantity: str = "emodulus") -> RegularGrid:
        """Regular grid of one of the table's columns over (abscissa,
        deformation), built on first use and cached (in memory, and on
        disk between processes: :mod:`.grid_cache`)

        Parameters
        ----------
        abscissa
            "area_um" or "volume"
        shape
            Number of grid nodes (abscissa, deformation)
        quantity
            The column looked up (default: the Young's modulus); the
            records where it is NaN are left out, so that its support
            is the convex hull of the others
        """
        if abscissa not in self.abscissae:
            raise LUTError(
                f"Table '{self.identifier}' has no '{abscissa}' axis "
                f"(it has {', '.join(self.abscissae)})!")
        if quantity not in self.quantities(abscissa):
            raise LUTError(
                f"Table '{self.identifier}' has no record quantity "
                f"'{quantity}' (it has "
                f"{', '.join(self.quantities(abscissa))})!")
        key = (abscissa, tuple(shape), quantity)
        with self._lock:
            if key not in self._grids:
                z = self.column(quantity)
                keep = np.isfinite(z)
                self._grids[key] = cached_grid(self.column(abscissa)[keep],
                                               self.column("deform")[keep],
                                               z[keep], shape=shape)
            return self._grids[key]

    def quantities(self, abscissa: str = "area_um") -> list[str]:
        """The columns that can be looked up over (`abscissa`,
        deformation): all but those two"""
        return [c for c in self.columns if c not in (abscissa, "deform")]

    def info(self) -> dict[str, Any]:
        """Summary for listings (``dclab-hyperlut luts``)"""
        ab = self.abscissae[0]
        rec = self.records
        return {
            "identifier": self.identifier,
            "geometry": self.geometry,
            "material": self.material,
            "fluid": self.fluid.describe(),
            "fluid_model": self.fluid.model,
            "channel_width_um": self.channel_width,
            "flow_rate_ul_s": self.flow_rate,
            "viscosity_mpa_s": self.reference_viscosity,
            "abscissa": ab,
            "area_um_range": ([float(rec["area_um"].min()),
                               float(rec["area_um"].max())]
                              if "area_um" in rec else None),
            "deform_range": [float(rec["deform"].min()),
                             float(rec["deform"].max())],
            "emodulus_range_kpa": [float(rec["emodulus"].min()),
                                   float(rec["emodulus"].max())],
            "records": int(len(rec)),
            "source": self.source,
            "path": str(self.path) if self.path else None,
        }

    # --- dclab's text format ------------------------------------------
    @classmethod
    def from_dclab(cls, lut_data: str | pathlib.Path | tuple,
                   source: Source | None = None) -> "LookupTable":
        """Load a table in dclab's format

        Parameters
        ----------
        lut_data
            A dclab identifier (built-in or registered), a path to a
            text file in dclab's format, or a tuple (array of shape
            (N, 3), metadata dict) as dclab's ``load_lut`` accepts
        source
            Override the source label
        """
        path = None
        if isinstance(lut_data, tuple):
            if len(lut_data) != 2:
                raise LUTError("A LUT tuple must be (array, metadata)!")
            data, meta = lut_data
            data = np.array(data, dtype=float)
            meta = copy.deepcopy(dict(meta))
            src = "file"
        elif pathlib.Path(lut_data).is_file():
            # a file: dclab's get_lut_path would return it (no dclab import)
            path, src = pathlib.Path(lut_data), "file"
            data, meta = _read_dclab_text(path)
        else:
            from dclab.features.emodulus import load as dload
            try:
                path = pathlib.Path(dload.get_lut_path(lut_data))
            except ValueError as exc:
                raise LUTError(str(exc)) from None
            internal = dload.get_internal_lut_names_dict()
            src = ("dclab" if str(lut_data) in internal
                   and not pathlib.Path(lut_data).exists() else "file")
            data, meta = _read_dclab_text(path)
        return cls._from_dclab_meta(data, meta, source or src, path)

    @classmethod
    def _from_dclab_meta(cls, data: npt.NDArray, meta: dict, source: str,
                         path: pathlib.Path | None) -> "LookupTable":
        where = f"'{path}'" if path else "the LUT tuple"
        try:
            columns = list(meta["column features"])
        except KeyError:
            raise LUTFormatError(f"{where}: metadata lack 'column features'"
                                 ) from None
        if data.ndim != 2 or data.shape[1] != len(columns):
            raise LUTFormatError(f"{where}: data of shape {data.shape} do "
                                 f"not match the columns {columns}!")
        if columns[1:] != ["deform", "emodulus"] \
                or columns[0] not in ABSCISSAE:
            raise LUTFormatError(
                f"{where}: columns must be (area_um or volume, deform, "
                f"emodulus), got {columns}!")
        for key in ("channel_width", "flow_rate", "fluid_viscosity"):
            if key not in meta:
                raise LUTFormatError(f"{where}: metadata lack '{key}'!")
        records = {col: data[:, i] for i, col in enumerate(columns)}
        fluid = Fluid.from_meta(meta, "fluid_consistency_coefficient" in meta,
                                "fluid_viscosity")
        model = str(meta.get("model", "linear elastic")).lower()
        material = "neo-hookean" if "hyper" in model or "neo" in model \
            else "linear-elastic"
        geometry = _DIMENSIONALITY.get(meta.get("dimensionality", "2Daxis"),
                                       meta.get("geometry", "cylinder"))
        provenance = {k: meta[k] for k in
                      ("software", "date", "authors", "publication",
                       "method", "commit_hash", "summary") if k in meta}
        identifier = meta.get("identifier") or (
            path.stem.removeprefix("lut_") if path else "unnamed")
        return cls(identifier=identifier, records=records,
                   geometry=geometry,
                   channel_width=float(meta["channel_width"]),
                   flow_rate=float(meta["flow_rate"]),
                   fluid=fluid,
                   reference_viscosity=float(meta["fluid_viscosity"]),
                   material=material, provenance=provenance,
                   source=source, path=path, meta=meta)

    def dclab_meta(self) -> dict:
        """Metadata in dclab's keys and units"""
        meta = {k: v for k, v in self.meta.items()
                if k not in ("column features", "column units")}
        meta.update({
            "identifier": self.identifier,
            "channel_width": self.channel_width,
            "channel_width_unit": "um",
            "flow_rate": self.flow_rate,
            "flow_rate_unit": "uL/s",
            "fluid_viscosity": self.reference_viscosity,
            "fluid_viscosity_unit": "mPa s",
            "dimensionality": {"cylinder": "2Daxis",
                               "square": "3D"}[self.geometry],
            "model": {"neo-hookean": "hyper-elastic solid (neo-Hookean)",
                      "linear-elastic": "linear elastic"}[self.material],
        })
        if self.fluid.model == "power-law":
            meta["fluid_consistency_coefficient"] = self.fluid.m
            meta["fluid_consistency_coefficient_unit"] = "Pa s^n"
            meta["fluid_flow_behaviour_index"] = self.fluid.n
        for key, value in self.provenance.items():
            meta.setdefault(key, value)
        return json.loads(json.dumps(meta, default=_json_default))

    def to_dclab_text(self, path: str | pathlib.Path,
                      abscissa: str | None = None) -> pathlib.Path:
        """Write the table in dclab's text format (for ``register_lut``)

        Parameters
        ----------
        path
            Output file
        abscissa
            "area_um" (default when present) or "volume"
        """
        path = pathlib.Path(path)
        abscissa = abscissa or self.abscissae[0]
        unit = UNITS[abscissa]
        lines = [f"# Young's modulus look-up table '{self.identifier}'",
                 f"# written by dclab-hyperlut {__version__}", "#",
                 "# BEGIN METADATA"]
        dump = json.dumps(self.dclab_meta(), indent=2, sort_keys=True)
        lines += ["# " + ln for ln in dump.splitlines()]
        lines += ["# END METADATA", "#",
                  f"# {abscissa} [{unit}]\tdeform\temodulus [kPa]"]
        data = np.column_stack([self.column(abscissa),
                                self.column("deform"),
                                self.column("emodulus")])
        body = "\n".join("\t".join(f"{v:.10e}" for v in row)
                         for row in data)
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text("\n".join(lines) + "\n" + body + "\n")
        tmp.replace(path)
        return path

    # --- our HDF5 format ----------------------------------------------
    def to_hdf5(self, path: str | pathlib.Path) -> pathlib.Path:
        """Write the table to an HDF5 file (this package's format)"""
        path = pathlib.Path(path)
        tmp = path.with_name(path.name + ".tmp")
        with h5py.File(tmp, "w") as h5:
            at = h5.attrs
            at["format"] = HDF5_FORMAT
            at["format_version"] = HDF5_FORMAT_VERSION
            at["identifier"] = self.identifier
            at["geometry"] = self.geometry
            at["material"] = self.material
            at["channel_width"] = self.channel_width
            at["channel_width_unit"] = "um"
            at["flow_rate"] = self.flow_rate
            at["flow_rate_unit"] = "uL/s"
            at["fluid_model"] = self.fluid.model
            at["fluid_viscosity"] = self.reference_viscosity
            at["fluid_viscosity_unit"] = "mPa s"
            if self.fluid.model == "power-law":
                at["fluid_consistency_coefficient"] = self.fluid.m
                at["fluid_consistency_coefficient_unit"] = "Pa s^n"
                at["fluid_flow_behaviour_index"] = self.fluid.n
            else:
                at["fluid_newtonian_viscosity"] = self.fluid.viscosity
            at["provenance"] = json.dumps(self.provenance, sort_keys=True,
                                          default=_json_default)
            at["metadata"] = json.dumps(self.dclab_meta(), sort_keys=True)
            grp = h5.create_group("records")
            for col in self.records.columns:
                ds = grp.create_dataset(
                    col, data=np.asarray(self.records[col], dtype=float))
                ds.attrs["unit"] = UNITS.get(col, "")
        tmp.replace(path)
        return path

    @classmethod
    def from_hdf5(cls, path: str | pathlib.Path,
                  source: Source = "file") -> "LookupTable":
        """Read a table from an HDF5 file written by :meth:`to_hdf5`"""
        path = pathlib.Path(path)
        try:
            h5 = h5py.File(path, "r")
        except OSError as exc:
            raise LUTFormatError(f"'{path}' is not a readable HDF5 file: "
                                 f"{exc}") from None
        with h5:
            at = h5.attrs
            if at.get("format") != HDF5_FORMAT:
                raise LUTFormatError(f"'{path}' is not a dclab-hyperlut "
                                     "table (attribute 'format')!")
            required = ("identifier", "geometry", "material",
                        "channel_width", "flow_rate", "fluid_model",
                        "fluid_viscosity")
            for key in required:
                if key not in at:
                    raise LUTFormatError(f"'{path}': attribute '{key}' is "
                                         "missing!")
            for key, unit in (("channel_width", "um"),
                              ("flow_rate", "uL/s"),
                              ("fluid_viscosity", "mPa s")):
                if at.get(f"{key}_unit") != unit:
                    raise LUTFormatError(
                        f"'{path}': '{key}' must be in {unit}, got "
                        f"{at.get(f'{key}_unit')!r}!")
            if "records" not in h5:
                raise LUTFormatError(f"'{path}': group 'records' missing!")
            cols = {}
            for name, ds in h5["records"].items():
                unit = ds.attrs.get("unit", "")
                if name in UNITS and unit != UNITS[name]:
                    raise LUTFormatError(
                        f"'{path}': records/{name} must be in "
                        f"'{UNITS[name]}', got {unit!r}!")
                cols[name] = ds[()]
            fluid = Fluid.from_meta(at, at["fluid_model"] == "power-law",
                                    "fluid_newtonian_viscosity")
            meta = json.loads(at.get("metadata", "{}"))
            return cls(identifier=str(at["identifier"]),
                       records=cols,
                       geometry=str(at["geometry"]),
                       channel_width=float(at["channel_width"]),
                       flow_rate=float(at["flow_rate"]),
                       fluid=fluid,
                       reference_viscosity=float(at["fluid_viscosity"]),
                       material=str(at["material"]),
                       provenance=json.loads(at.get("provenance", "{}")),
                       source=source, path=path, meta=meta)


def _json_default(obj):
    if isinstance(obj, (np.floating, np.integer)):
        return obj.item()
    if isinstance(obj, (datetime.date, pathlib.Path)):
        return str(obj)
    raise TypeError(f"Cannot serialise {type(obj)}")


def _read_dclab_text(path: pathlib.Path) -> tuple[npt.NDArray, dict]:
    """dclab's ``load_mtext`` with clear errors for malformed files"""
    from ._dclab_light import submodule
    load_mtext = submodule("features.emodulus.load").load_mtext
    try:
        data, meta = load_mtext(path)
    except (AssertionError, KeyError) as exc:
        raise LUTFormatError(_diagnose_text(path) or
                             f"'{path}': malformed LUT file ({exc!r})"
                             ) from None
    except (ValueError, json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise LUTFormatError(f"'{path}': not a LUT file in dclab's format: "
                             f"{exc}") from None
    return np.atleast_2d(data), meta


def _diagnose_text(path: pathlib.Path) -> str | None:
    """Name the missing metadata key or the wrong unit of a text LUT"""
    dump, header, injson = [], "", False
    for line in path.read_text(errors="replace").splitlines():
        if line.startswith("# BEGIN METADATA"):
            injson = True
        elif line.startswith("# END METADATA"):
            injson = False
        elif injson:
            dump.append(line.strip("#").strip())
        elif line.strip().startswith("#"):
            header = line
        elif line.strip():
            break
    meta = json.loads("\n".join(dump))
    for key, unit in (("channel_width", "um"), ("flow_rate", "uL/s"),
                      ("fluid_viscosity", "mPa s")):
        if key not in meta:
            return f"'{path}': metadata lack '{key}'!"
        if meta.get(f"{key}_unit") != unit:
            return (f"'{path}': '{key}' must be in '{unit}', got "
                    f"{meta.get(f'{key}_unit')!r}!")
    for item in header.strip("# ").split("\t"):
        ft, _, un = item.strip().partition(" ")
        un = un.strip("[]")
        if ft in UNITS and un != UNITS[ft]:
            return (f"'{path}': column '{ft}' must be in '{UNITS[ft]}', "
                    f"got '{un}'!")
    return None


def file_digest(path: str | pathlib.Path) -> str:
    """MD5 of a file's content (hex)"""
    md5 = hashlib.md5()
    with open(path, "rb") as fd:
        for block in iter(lambda: fd.read(1 << 20), b""):
            md5.update(block)
    return md5.hexdigest()
