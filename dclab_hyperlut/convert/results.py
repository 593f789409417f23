"""The outcome of a conversion, per file and in total"""
from __future__ import annotations

from dataclasses import dataclass, field
import signal

#: Fraction of events without a modulus above which a converted file is
#: flagged on the console (dclab's warning threshold)
FEW_VALID_FRACTION = 0.9


class ConversionInterrupted(KeyboardInterrupt):
    """The run was stopped by a signal to it (SIGINT, SIGTERM, SIGHUP)"""

    def __init__(self, signum: int = signal.SIGINT,
                 summary: "ConversionSummary | None" = None):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum
        #: the files finished before the signal
        self.summary = summary


@dataclass
class FileResult:
    """Outcome of one file: "converted", "skipped", "conflict", "failed"
    """
    path_in: str
    path_out: str | None
    status: str
    message: str = ""
    events: int = 0
    #: events that got a finite modulus
    valid: int = 0
    seconds: float = 0.0
    #: notes for the console (a shadowed feature, waiting for a lock)
    notes: list[str] = field(default_factory=list)

    @property
    def few_valid(self) -> bool:
        """Converted, but fewer than 90 % of the events have a modulus"""
        return (self.status == "converted" and self.events > 0
                and self.valid < FEW_VALID_FRACTION * self.events)

    def describe_valid(self) -> str:
        """"N of M events got a modulus" """
        share = 100 * self.valid / self.events if self.events else 0
        return (f"{self.valid} of {self.events} events ({share:.0f} %) got a "
                "modulus")


@dataclass
class ConversionSummary:
    """Outcome of :func:`dclab_hyperlut.convert.convert`"""
    results: list[FileResult] = field(default_factory=list)
    seconds: float = 0.0
    #: the folders given that hold no .rtdc file
    empty_folders: list[str] = field(default_factory=list)

    def count(self, status: str) -> int:
        return sum(r.status == status for r in self.results)

    @property
    def events(self) -> int:
        """Events of the converted files"""
        return sum(r.events for r in self.results if r.status == "converted")

    @property
    def valid(self) -> int:
        """Events of the converted files that got a modulus"""
        return sum(r.valid for r in self.results if r.status == "converted")

    @property
    def ok(self) -> bool:
        """No file failed, no output was in conflict, and there was
        something to convert"""
        return bool(self.results) and not (self.count("failed")
                                            or self.count("conflict"))

    def describe(self) -> str:
        rate = self.events / self.seconds if self.seconds else 0
        few = sum(r.few_valid for r in self.results)
        text = (f"{self.count('converted')} converted, "
                f"{self.count('skipped')} skipped, "
                f"{self.count('conflict')} conflicts, "
                f"{self.count('failed')} failed; {self.events} events "
                f"({self.valid} with a modulus) in {self.seconds:.1f} s "
                f"({rate:.3g} events/s)")
        if few:
            text += f"; {few} converted with fewer than 90 % of their " \
                    "events in the table"
        return text
