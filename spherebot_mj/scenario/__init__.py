"""The scenario layer: one typed, validated description of a run.

* :mod:`.fields`: field-level validation (types, bounds, choices) shared by the sections;
* :mod:`.sections`: robot, controller, initial state, contact, ground, actuators, wheels,
  simulation, checks;
* :mod:`.names`: names that become file names (:func:`check_name`, :func:`slug`);
* :mod:`.consistency`: the checks across sections (and the warnings);
* :mod:`.derived`: what follows from the sections (the inertia a law acts on, its values, ...);
* :mod:`.io`: the document form: the tables (:data:`SECTIONS`), dicts and TOML;
* :mod:`.core`: the :class:`Scenario` that assembles them, and :func:`from_dict`;
* :mod:`.builtin`: the built-in scenarios and :func:`load`.

Everything below the scenario (control laws, simulators, checks, reports) reads its
parameters from a :class:`Scenario`; nothing here imports those layers.
"""

from .builtin import BUILTIN, builtin, load
from .core import Scenario, from_dict
from .io import SECTIONS, to_dict, to_toml
from .names import check_name, slug
from .sections import (
    CLAIMS,
    INTEGRATORS,
    REQUIRED_CHOICES,
    SOLVERS,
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

__all__ = [
    "BUILTIN", "CLAIMS", "INTEGRATORS", "REQUIRED_CHOICES", "SECTIONS", "SOLVERS",
    "Actuators", "Checks", "Contact", "Controller", "Ground", "Initial", "Robot", "Scenario", "Simulation",
    "Wheels",
    "builtin", "check_name", "from_dict", "load", "slug", "to_dict", "to_toml",
]
