"""The version-neutral part of every Python-flavour FMU: declare, start, advance, publish.

A model slave knows nothing of pythonfmu or of an FMI version. It reads its variables
from the FMU's declaration (`fmu.toml`, see `declarations`), keeps each as an attribute
named like it, and says how to build its model from the parameters (`start`), how to
advance it (`advance`), what to show (`publish`) and what its internal state is. An FMI
binding (`pythonfmu2` for FMI 2.0) mixes it in and supplies `log(message)`,
`instance_name`, `modelName` and `resources`. Errors never leave the FMI calls: they are
logged as one line naming the instance and refused through the call's status.

Timing of discrete CPG updates: see `obbcpg.core.timing`.
"""

from __future__ import annotations

import math
from functools import lru_cache
from abc import abstractmethod
from pathlib import Path
from typing import Any

from ..core import transition
from ..core.params import check_update_period
from ..core.timing import MAX_WORK_PER_STEP, TIME_TOLERANCE, last_update_within, too_much_work
from .declarations import FmuDeclaration, load_declaration

#: Inside a built FMU: where the manifest and the data files are, under resources/.
DATA = "data"


@lru_cache(maxsize=None)
def carried_declaration(resources: str) -> FmuDeclaration:
    """The declaration an FMU carries in its resources folder, read once per process and folder."""
    return load_declaration(Path(resources), data_root=Path(resources) / DATA)


class Slave:
    """The model side of an FMU. Subclasses implement `start()`, `advance(t, h)`, `publish()`,
    `model_state()` and `restore_model(state)`."""

    declaration: FmuDeclaration
    resources: str
    instance_name: str
    modelName: str

    def declare(self) -> None:
        """Read the carried declaration; every variable becomes an attribute holding its start."""
        self.declaration = carried_declaration(str(self.resources))
        self.start_time = 0.0  #: s, from setupExperiment
        self.time = 0.0  #: s, the instance's time: start_time, then t + h after each accepted step
        self._refusal: str | None = None  #: why the instance is in the error state, if it is
        self.mode = "instantiated"  #: FMI 2 state: instantiated, initialisation, stepping
        for variable in self.declaration.variables:
            setattr(self, variable.name, variable.start)

    def data_file(self, relative: str) -> Path:
        """A file the FMU carries (a repository-relative path of the manifest's `data`)."""
        return Path(self.resources) / DATA / relative

    # -- what the binding calls --------------------------------------------------------------
    def fail(self, what: str, error: Exception) -> str:
        """Log `error` as one line naming the instance; return the line."""
        message = f"{self.modelName} '{self.instance_name}': {error}; {what}"
        self.log_error(message)
        return message

    def refuse(self, error: str) -> None:
        """Refuse a call that has no status of its own to return: log it, enter the error
        state (every later doStep returns Error)."""
        message = self.fail("call refused, the instance is in the error state", ValueError(error))
        self._refusal = self._refusal or message

    def enter_initialisation(self) -> None:
        if self.mode != "instantiated":
            self.refuse(f"enterInitializationMode in the {self.mode} state")
        self.mode = "initialisation"

    def initialise(self) -> bool:
        """Build the model from the parameters; False (logged) when they are refused."""
        if self.mode != "initialisation":
            self.refuse(f"exitInitializationMode in the {self.mode} state; call enterInitializationMode first")
            return False
        self.mode = "stepping"
        self.time = self.start_time
        try:
            self.start()
            self.publish()
        except Exception as error:  # noqa: BLE001 -- nothing may escape to the FMI layer
            self._refusal = self.fail("initialisation refused", error)
            self.show_requested()
        return self._refusal is None

    def step(self, current_time: float, step_size: float) -> bool:
        """One communication step; False (logged, state kept) when it is refused."""
        if self.mode != "stepping":
            self.refuse(f"doStep in the {self.mode} state; initialise first (enter/exitInitializationMode)")
            return False
        if self._refusal:
            self.log_error(f"{self._refusal}; no step is possible")
            return False
        try:
            check_step(current_time, step_size, self.time)
            if self.advance(current_time, step_size) is not False:
                self.publish()
        except Exception as error:  # noqa: BLE001
            self.fail(f"step from t = {current_time:g} s refused, state kept", error)
            return False
        self.time = current_time + step_size
        return True

    def show_requested(self) -> None:
        """After a refused initialisation: outputs that echo parameters show the values asked for."""

    @abstractmethod
    def log_error(self, message: str) -> None:
        """Send one error line to the host's logger (the binding's job)."""

    # -- what a model provides ------------------------------------------------------------
    @abstractmethod
    def start(self) -> None:
        """Check the parameters and build the model (ValueError naming a bad one)."""

    @abstractmethod
    def advance(self, t: float, h: float) -> bool | None:
        """Advance the model over (t, t + h] s; raise ValueError, before changing anything, to refuse.
        Return False when nothing changed (the outputs are then not published again)."""

    @abstractmethod
    def publish(self) -> None:
        """Copy the model's state to the output variables."""

    @abstractmethod
    def model_state(self) -> Any:
        """Everything that determines the model's future, JSON-serialisable."""

    @abstractmethod
    def restore_model(self, state: Any) -> None:
        """Restore a `model_state()`."""


def check_step(t: float, h: float, now: float) -> None:
    """A communication step as FMI defines it: t (s) finite and the instance's time `now`
    (within TIME_TOLERANCE of max(|now|, h)), h (s) finite and > 0; else ValueError."""
    if not math.isfinite(t):
        raise ValueError(f"currentCommunicationPoint = {t!r}: must be finite")
    if not (math.isfinite(h) and h > 0):
        raise ValueError(f"communicationStepSize = {h!r}: must be finite and > 0")
    if not abs(t - now) <= TIME_TOLERANCE * max(abs(now), h):
        raise ValueError(f"currentCommunicationPoint = {t!r} s: the instance is at t = {now!r} s")


class CpgSlave(Slave):
    """A CPG of discrete updates: subclasses give `make_cpg()` and `reversibilities_in_force()`."""

    def start(self) -> None:
        check_update_period(self.update_period)
        self.cpg = self.make_cpg()

    def advance(self, t: float, h: float) -> bool | None:
        elapsed, period = t + h - self.start_time, self.update_period
        # the updates the step makes; inf past counting (a period near 0): refused before any
        due = last_update_within(elapsed, period) - self.cpg.k if math.isfinite(elapsed / period) else math.inf
        if due > MAX_WORK_PER_STEP:
            raise too_much_work(f"step of h = {h:g} s", float(due), f"updates of update_period = {period:g} s")
        if due <= 0:
            return False  # no update inside the step: the outputs stay as published
        # Inputs are constant over the step: check them before the first update.
        r = self.reversibilities_in_force(self.start_time + (self.cpg.k + 1) * period)
        for _ in range(due):
            self.cpg.step(r)
        return None

    def show_requested(self) -> None:
        """Each `r_G_eff` output shows r_G + s_G * dr_G as set (transition.in_force), not the
        model's last value."""
        for v in self.declaration.variables:
            group = transition.effective_group(v.name) if v.causality == "output" else None
            if group:
                s, dr = transition.signal_names(group)
                try:
                    value = int(transition.in_force(getattr(self, f"r_{group}"), getattr(self, s, 0),
                                                    getattr(self, dr, 0)))
                except Exception:  # noqa: BLE001 -- a value that is no number stays as it was
                    continue
                if -2**31 <= value < 2**31:  # an Integer; another stays as it was
                    setattr(self, v.name, value)

    def model_state(self) -> Any:
        return self.cpg.get_state()

    def restore_model(self, state: Any) -> None:
        """The network's state, its update counter the one the instance's time gives."""
        self.cpg.set_state(state)
        if self.cpg.k != last_update_within(self.time - self.start_time, self.update_period):
            raise ValueError(f"update counter k = {self.cpg.k} at t = {self.time:g} s")

    @abstractmethod
    def make_cpg(self):
        """A `FastCpg` built from the parameters."""

    @abstractmethod
    def reversibilities_in_force(self, t: float) -> tuple[int, ...]:
        """Per-neuron reversibilities from parameters and inputs; ValueError naming one not in
        1..2**31 - 1 (an Integer: the r_*_eff outputs show it) at t (s), see `check_effective`."""


def check_effective(name: str, value: int, t: float) -> None:
    """ValueError unless the effective reversibility `value` of `name` (r_i, r_flexor, ...) at t (s)
    is 1..2**31 - 1."""
    if value < 1:
        raise ValueError(f"effective {name} = {value} at t = {t:g} s; a reversibility must be >= 1")
    if value >= 2**31:
        raise ValueError(f"effective {name} = {value} at t = {t:g} s; a reversibility must be <= 2147483647")
