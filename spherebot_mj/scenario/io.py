"""A scenario's document form: the tables it has (:data:`SECTIONS`), reading them into the
sections (:func:`read_sections`, with the one-line errors for unknown keys), and writing a
scenario back out as plain dicts (:func:`to_dict`) or TOML (:func:`to_toml`).
:func:`~spherebot_mj.scenario.core.from_dict` builds the :class:`Scenario` from what
:func:`read_sections` gives."""

from __future__ import annotations

import dataclasses
import difflib
from typing import TYPE_CHECKING, Any

from ..control import registry
from ..errors import ScenarioError
from .fields import unknown_key_error
from .sections import (  # the package re-exports the sections' constants from sections.py itself
    Actuators,
    Checks,
    Contact,
    Controller,
    Ground,
    Initial,
    Robot,
    Simulation,
    Wheels,
)
from .sensing import Sensing

if TYPE_CHECKING:
    from .core import Scenario

SECTIONS: dict[str, type] = {
    "robot": Robot,
    "controller": Controller,
    "initial": Initial,
    "contact": Contact,
    "ground": Ground,
    "actuators": Actuators,
    "wheels": Wheels,
    "simulation": Simulation,
    "checks": Checks,
    "sensing": Sensing,
}
OPTIONAL_SECTIONS = ("wheels", "sensing")  # None unless the scenario has them (and then not written out)


def read_sections(data: dict[str, Any]) -> dict[str, Any]:
    """The keyword arguments of a ``Scenario`` from a nested dict (as read from TOML): the
    name as given, each table as its section. Raises ScenarioError on an unknown table or
    key (naming the section a misplaced key belongs in)."""
    kwargs: dict[str, Any] = {}
    for key, value in data.items():
        if key == "name":
            kwargs["name"] = value
            continue
        if key not in SECTIONS:
            raise unknown_key_error(key, "", ["name", *SECTIONS])
        cls = SECTIONS[key]
        if not isinstance(value, dict):
            raise ScenarioError(f"[{key}] must be a table, got {value!r}")
        if cls is Controller:
            kwargs[key] = _controller(value)
            continue
        names = [f.name for f in dataclasses.fields(cls)]
        for sub in value:
            if sub not in names:
                elsewhere = [other for other, c in SECTIONS.items() if other != key
                             and sub in {f.name for f in dataclasses.fields(c)}]
                if elsewhere:  # a key of another section: say where it lives
                    raise ScenarioError(f"unknown key '{sub}' in [{key}]: it belongs in [{elsewhere[0]}] "
                                        f"({elsewhere[0]}.{sub})")
                raise unknown_key_error(sub, key, names)
        kwargs[key] = cls(**value)
    return kwargs


def _controller(table: dict[str, Any]) -> Controller:
    """The [controller] table: common keys, and the keys of its law as the law's parameters."""
    common = [f.name for f in dataclasses.fields(Controller) if f.name != "params"]
    law = table.get("law", "paper")
    settable: tuple[str, ...] = ()
    if isinstance(law, str):
        settable = registry.resolve(law).settable()
    params = {k: v for k, v in table.items() if k not in common}
    for k in params:
        if k not in settable:
            listed = ", ".join(settable) or "none"
            close = difflib.get_close_matches(k, [*settable, *common], n=1, cutoff=0.5)
            hint = f"did you mean '{close[0]}'? " if close else ""
            raise ScenarioError(f"unknown key '{k}' in [controller]: {hint}law '{law}' has the parameters "
                                f"{listed}; common keys: {', '.join(common)}")
    return Controller(**{k: v for k, v in table.items() if k in common}, params=tuple(params.items()))


def to_dict(scenario: Scenario) -> dict[str, Any]:
    """The scenario as plain nested dicts and lists (None values omitted), TOML-ready."""

    def plain(v: Any) -> Any:
        return [plain(x) for x in v] if isinstance(v, tuple) else v

    out: dict[str, Any] = {"name": scenario.name}
    for key in SECTIONS:
        section = getattr(scenario, key)
        if section is None:  # an optional section the scenario does not have
            continue
        out[key] = {
            f.name: plain(getattr(section, f.name))
            for f in dataclasses.fields(section)
            if getattr(section, f.name) is not None and f.name != "params"
        }
    c = out["controller"]  # law, then its parameters, then the common keys
    out["controller"] = {"law": c.pop("law"), **scenario.controller.law_params, **c}
    return out


def to_toml(scenario: Scenario, *, comments: bool = False) -> str:
    """TOML text that ``load`` reads back to an equal scenario.

    With ``comments``, each key carries its unit and meaning, and the optional keys
    left unset appear commented out (a template to edit).
    """

    def fmt(v: Any) -> str:
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, str):
            return '"' + v.replace("\\", "\\\\").replace('"', '\\"') + '"'
        if isinstance(v, float):
            return repr(v)
        if isinstance(v, list):
            return "[" + ", ".join(fmt(x) for x in v) + "]"
        return str(v)

    data = to_dict(scenario)
    lines = [f"name = {fmt(data.pop('name'))}"]
    law = scenario.law
    for key, section in data.items():
        lines += ["", f"[{key}]"]
        helps = {f.name: f.metadata["spec"].help for f in dataclasses.fields(SECTIONS[key])
                 if "spec" in f.metadata}
        if key == "controller":
            helps.update({p.name: f"law {law.name}: {p.help}" for p in law.params if p.help})
        for k, v in section.items():
            line = f"{k} = {fmt(v)}"
            lines.append(f"{line:40s} # {helps[k]}" if comments and helps.get(k) else line)
        if comments:
            lines += [f"# {k} ={' ' * max(1, 36 - len(k))}# {h}"
                      for k, h in helps.items() if k not in section]
    return "\n".join(lines) + "\n"
