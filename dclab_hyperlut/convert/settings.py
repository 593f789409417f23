"""What a conversion's Young's modulus is computed with"""
from __future__ import annotations

from dataclasses import asdict, dataclass
import hashlib
import json
import math

from ..dataset import DEFAULT_VISC_MODEL
from ..viscosity import PowerLaw


@dataclass(frozen=True)
class ConvertSettings:
    """The options of a conversion

    ``None`` means: from the measurement's metadata. See
    :func:`dclab_hyperlut.convert.convert` for the meaning of each field.
    """
    lut: str
    medium: str | None = None
    temperature: float | None = None
    visc_model: str = DEFAULT_VISC_MODEL
    viscosity: float | None = None
    power_law: tuple[float, float] | None = None
    px_um: float | None = None
    channel_width: float | None = None
    flow_rate: float | None = None
    copy_features: bool = False

    def __post_init__(self):
        for name in ("temperature", "viscosity", "px_um", "channel_width",
                     "flow_rate"):
            value = getattr(self, name)
            if value is not None and not math.isfinite(value):
                raise ValueError(f"{name.replace('_', ' ')} must be a "
                                 f"finite number, got {value}")
        for name in ("viscosity", "channel_width", "flow_rate"):
            value = getattr(self, name)
            if value is not None and value <= 0:
                raise ValueError(f"{name.replace('_', ' ')} must be "
                                 f"positive, got {value}")
        if self.px_um is not None and self.px_um < 0:
            raise ValueError(f"pixel size must not be negative, got "
                             f"{self.px_um}")
        if self.temperature is not None and self.temperature <= -273.15:
            raise ValueError(f"temperature {self.temperature} degC is below "
                             "absolute zero")

    def medium_argument(self):
        """The `medium` for :func:`dclab_hyperlut.emodulus`"""
        if self.power_law is not None:
            return PowerLaw(*self.power_law)
        if self.viscosity is not None:
            return float(self.viscosity)
        return self.medium

    def digest(self) -> str:
        """MD5 of the settings (the table's content is hashed apart)"""
        dump = json.dumps(asdict(self), sort_keys=True)
        return hashlib.md5(dump.encode()).hexdigest()
