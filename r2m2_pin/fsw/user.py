"""A scenario's ``[[flight_software]]`` entries: re-rate a shipped task, replace it by the user's
class, or add the user's task (see r2m2_pin.scenario.TaskSpec)."""

from __future__ import annotations

import importlib
import sys
from pathlib import Path

from ..errors import SpecError, closest
from . import check_task


def load_class(text: str, where: str, source: str, base: Path | None):
    """The class ``module:Class`` (the module importable, or a file in the scenario's folder)."""
    module, _, name = text.partition(":")
    if not module or not name:
        raise SpecError(source, where, text, 'must be "module:Class"')
    added = base is not None and str(base) not in sys.path
    if added:
        sys.path.insert(0, str(base))
    try:
        mod = importlib.import_module(module)
    except Exception as exc:  # noqa: BLE001 - any failure to import is the entry's
        raise SpecError(source, where, text, f"cannot import {module!r}: {exc}") from None
    finally:
        if added:
            sys.path.remove(str(base))
    cls = getattr(mod, name, None)
    if cls is None:
        have = sorted(k for k in vars(mod) if not k.startswith("_"))
        raise SpecError(
            source, where, text, f"no {name!r} in {module} (have {closest(name, have)})"
        )
    return cls


def apply_entries(tasks: list, entries, period: float, source: str, base: Path | None) -> list:
    """``tasks`` (the shipped ones, in order) with the scenario's entries applied."""
    tasks = list(tasks)
    for k, e in enumerate(entries):
        where = f"flight_software[{k}]"
        names = [t.name for t in tasks]
        if e.class_ is None:
            if e.name not in names:
                raise SpecError(
                    source, f"{where}.name", e.name,
                    f"no such task to re-rate (have {closest(e.name, names)}); give a class "
                    "to add one",
                )  # fmt: skip
            task = tasks[names.index(e.name)]
            if e.parameters:
                raise SpecError(source, f"{where}.parameters", e.parameters,
                                "parameters need a class")  # fmt: skip
        else:
            cls = load_class(e.class_, f"{where}.class", source, base)
            try:
                task = cls(**e.parameters)
            except Exception as exc:  # noqa: BLE001 - the user's constructor
                raise SpecError(
                    source, f"{where}.parameters", e.parameters,
                    f"{e.class_}({', '.join(e.parameters)}) failed: {type(exc).__name__}: {exc}",
                ) from None  # fmt: skip
        task.name = e.name
        task.period = e.period if e.period is not None else getattr(task, "period", period)
        if task.period is None:
            task.period = period
        task.offset, task.latency = e.offset, e.latency
        try:
            check_task(task)
        except ValueError as exc:
            raise SpecError(source, where, e.class_ or e.name, str(exc)) from None
        if e.name in names:
            if e.after is not None:
                raise SpecError(source, f"{where}.after", e.after,
                                "a replaced task keeps its place")  # fmt: skip
            tasks[names.index(e.name)] = task
        elif e.after is None:
            tasks.append(task)
        elif e.after in names:
            tasks.insert(names.index(e.after) + 1, task)
        else:
            raise SpecError(source, f"{where}.after", e.after,
                            f"no such task (have {closest(e.after, names)})")  # fmt: skip
    return tasks
