"""``validate``: the three models on scenarios, the paper's claims judged, a report."""

from __future__ import annotations

import os
import sys
import tempfile
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from ..errors import UsageError
from ..scenario import Scenario
from ..scenario.builtin import DEFAULT_SCENARIOS  # re-exported: what validate runs by default


@dataclass(frozen=True)
class Verdict:
    """One claim or check of one model on one scenario.

    ``check``: ``position``, ``spin``, ``line_of_sight`` (the paper's claims, judged on
    the run's tail), ``no_warnings`` (ran to the end without divergence or warnings) or
    ``law_answered`` (model ``"every run"``: the law answered with three finite torques in
    every run of the study; always required) or ``contact_physical`` (model ``"mujoco"``: its
    main run is no contact artefact, :mod:`spherebot_mj.checks.artefacts`; always required).
    ``value``: the largest error over the tail, in ``unit`` (None when not evaluated).
    ``required``: whether it decides ``ValidationResult.passed``.
    """

    scenario: str
    model: str
    check: str
    holds: bool
    required: bool
    value: float | None = None
    unit: str = ""
    tolerance: float | None = None
    statement: str = ""

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


@dataclass(frozen=True)
class ValidationResult:
    """What ``validate`` found.

    Attributes:
      passed: every required verdict holds (what ``spherebot-mj validate`` exits 0 on).
      verdicts: every claim and check, per scenario and model.
      metrics: ``{scenario: {model: metrics dict}}``, as in ``metrics.json``.
      out: the folder holding the runs (resumable), or None when it was temporary.
      report: ``report.html`` when one was written, else None.
      analysis: everything the report shows, as plain data.
    """

    passed: bool
    verdicts: list[Verdict]
    metrics: dict[str, dict[str, dict[str, Any]]]
    out: Path | None
    report: Path | None
    analysis: dict[str, Any] = field(repr=False)

    def failed(self) -> list[Verdict]:
        """The required verdicts that do not hold."""
        return [v for v in self.verdicts if v.required and not v.holds]

    def to_dict(self) -> dict[str, Any]:
        return {"passed": self.passed, "verdicts": [v.to_dict() for v in self.verdicts],
                "metrics": self.metrics, "out": None if self.out is None else str(self.out),
                "report": None if self.report is None else str(self.report)}

    def to_pandas(self) -> Any:
        """The verdicts as a ``pandas.DataFrame`` (pandas: ``pip install 'spherebot-mj[analysis]'``)."""
        from ..sim.trajectory import require_pandas

        return require_pandas().DataFrame([v.to_dict() for v in self.verdicts])


def _verdicts(a: dict[str, Any]) -> list[Verdict]:
    out = [Verdict(scenario=c["scenario"], model=c["model"], check=c["claim"], holds=c["holds"],
                   required=c["required"], value=c["value"], unit=c["unit"],
                   tolerance=c["tolerance"], statement=c["statement"]) for c in a["claims"]]
    out += [Verdict(scenario=c["scenario"], model=c["model"], check=c["check"], holds=c["holds"],
                    required=c["required"], statement=c["detail"]) for c in a["checks"]]
    return out


def validate(
    scenarios: Sequence[str | Path | Scenario] = DEFAULT_SCENARIOS, *,
    out: str | Path | None = None, full: bool = False, require: Sequence[str] | str | None = None,
    videos: bool = False, robustness: bool = False, log: Callable[[str], None] | None = None,
    jobs: int | None = None,
) -> ValidationResult:
    """Run the paper, rolling and MuJoCo models on ``scenarios`` and judge the claims.

    Args:
      scenarios: built-in names, TOML paths or ``Scenario`` objects.
      out: folder for the runs, ``metrics.json`` and ``report.html``; a second call on
        the same folder reuses every run whose inputs are unchanged. None: a temporary
        folder, removed afterwards, and no report.
      full: the enlarged mass and timestep studies (minutes, not seconds).
      require: the checks that decide ``passed`` (``position``, ``spin``,
        ``line_of_sight``, ``no_warnings``), overriding the scenarios' ``checks.required``:
        a list, or one string of names separated by commas (``"position,spin"``).
      videos: render the report's videos (needs an OpenGL backend, ``MUJOCO_GL``).
      robustness: run the built-in robustness sweep into the report.
      log: called with one line per step (default: silent).
      jobs: runs simulated at once, each in its own process (default: every CPU this process
        may use; 1: one after another, in this process; never more processes than runs or
        CPUs). The results do not depend on it. A script that calls ``validate`` outside
        ``if __name__ == "__main__":`` runs them in this process, with a note (a worker
        process would run the script again).
    """
    from ..validation import study
    from .runs import load_scenario, short_repr, warn_if_edited, whole

    say = log or (lambda line: None)
    note = log or (lambda line: print(line, file=sys.stderr, flush=True))  # said even when silent
    if isinstance(scenarios, (str, os.PathLike, Scenario)):
        scenarios = [scenarios]  # one scenario, not the letters of its name
    if isinstance(scenarios, (bytes, dict)) or not isinstance(scenarios, Iterable):
        raise UsageError(f"scenarios = {short_repr(scenarios)}: give a scenario (a built-in name "
                         "such as paper-a, a TOML path or a Scenario) or a list of them")
    if out is not None and not isinstance(out, (str, os.PathLike)):
        raise UsageError(f"out = {short_repr(out)} (--out): give a folder's path, or None")
    if out is None and videos:
        raise UsageError("videos=True needs out=...: the videos go into the report's folder")
    loaded = [load_scenario(s) for s in scenarios]
    for s in loaded:
        warn_if_edited(s)
    if not loaded:
        raise UsageError("no scenarios to validate: name at least one (e.g. paper-a)")
    if len({s.name for s in loaded}) < len(loaded):
        raise UsageError("two scenarios share a name: give each scenario file a distinct 'name'")
    require = _checked_require(require)
    jobs = whole("jobs", jobs, "--jobs", least=1, hint=" (1: serial)")
    opts = study.Options.full(require=require) if full else study.Options(require=require)
    if out is None:
        with tempfile.TemporaryDirectory(prefix="spherebot-validate-") as tmp:
            return _validate(loaded, Path(tmp), opts, keep=False, videos=False,
                             robustness=robustness, say=say, jobs=jobs, note=note)
    from ..paths import locked
    from .runs import writable

    folder = writable(out, "out", "--out")
    with locked(folder, what="validate", label=f"out = {out} (--out)"):  # one writer at a time
        return _validate(loaded, folder, opts, keep=True, videos=videos, robustness=robustness,
                         say=say, jobs=jobs, note=note)


def _checked_require(require: Any) -> tuple[str, ...] | None:
    """``require`` as a tuple of check names (a list, or one comma-separated string as
    ``--require`` takes), or None; a one-line UsageError on anything else, an empty string
    included (it names no check: None keeps the scenarios' own)."""
    from ..scenario import REQUIRED_CHOICES
    from .runs import short_repr

    if require is None:
        return None
    valid = ", ".join(REQUIRED_CHOICES)
    if isinstance(require, str):  # one name, or names separated by commas as --require takes
        names = [x.strip() for x in require.split(",") if x.strip()]
        if not names:
            raise UsageError(f"require = {require!r} (--require) names no check: give some of {valid}, "
                             "or None for the scenarios' own checks.required")
        require = names
    elif not isinstance(require, Iterable):
        raise UsageError(f"require = {short_repr(require)} (--require): give check names "
                         f"({valid}) as a list or one comma-separated string")
    require = tuple(require)
    for x in require:
        if not isinstance(x, str) or x not in REQUIRED_CHOICES:
            raise UsageError(f"require = {short_repr(x)} (--require): valid checks are {valid}")
    return require


def _validate(scenarios: list[Scenario], out: Path, opts: Any, *, keep: bool, videos: bool,
              robustness: bool, say: Callable[[str], None], jobs: int | None,
              note: Callable[[str], None]) -> ValidationResult:
    import time

    from ..errors import SpherebotError
    from ..validation import analysis, study

    # never more processes than CPUs; none when the main script would re-run this call in them
    jobs = study.workers_for(study.available_cpus() if jobs is None else jobs, sys.maxsize, note)
    say(f"validating {', '.join(s.name for s in scenarios)} into {out}/ ({jobs} at a time)")
    from ..checks import feasibility

    for s in scenarios:  # known before any run: a finding, not an error (the runs go on)
        if (f := feasibility.assess(s)) is not None and not f.feasible:
            say(f"{s.name}: {f.sentence()}")
    t0 = time.perf_counter()
    study.execute(scenarios, out, opts, log=say, jobs=jobs)
    say(f"        simulations {time.perf_counter() - t0:5.1f} s")
    if robustness:
        from .sweeps import load_sweep, sweep

        spec = load_sweep("robustness")
        t0 = time.perf_counter()
        say(f"robustness sweep '{spec.name}': {spec.n_runs} runs (batched) ...")
        sweep(spec, out / "robustness", overwrite=True, report=False, keep=False, log=say)
        say(f"        robustness sweep {time.perf_counter() - t0:5.1f} s")
    if videos:
        from ..video import encode

        t0 = time.perf_counter()
        try:
            encode.report_videos(out, [s.name for s in scenarios], log=say, jobs=jobs)
        except SpherebotError as exc:
            say(f"warning: no videos in the report: {exc}")
        say(f"        videos {time.perf_counter() - t0:5.1f} s")
    if keep:
        from .. import report

        t0 = time.perf_counter()
        say("building the report ...")
        a = report.build(out, jobs=jobs)
        say(f"        report {time.perf_counter() - t0:5.1f} s")
    else:
        a = analysis.analyze(out)
    return ValidationResult(passed=a["passed"], verdicts=_verdicts(a), metrics=a["runs"],
                            out=out if keep else None,
                            report=out / "report.html" if keep else None, analysis=a)
