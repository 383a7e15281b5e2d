"""``simulate``, ``model`` and ``scenario``: one run, the compiled MJCF, scenario templates."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from ..errors import SimulationError
from ..paths import locked, writable_dir, writable_file
from ..sim.run import MODELS
from .progress import progress_bar

# where a law's belief comes from, when not from a [controller] key of its own name
BELIEVED_FROM = {"J1": "controller.inertia", "J2": "controller.inertia", "J3": "controller.inertia",
                 "n1": "the floor's normal, ground.slope_deg and slope_azimuth_deg",
                 "n2": "the floor's normal, ground.slope_deg and slope_azimuth_deg",
                 "gravity": "simulation.gravity"}


def run_model(scenario: Any, model: str) -> Any:
    """Simulate one model with a progress bar; returns the Trajectory."""
    from ..api import simulate

    label = f"{scenario.name}/{model}"
    with progress_bar(scenario.simulation.duration, label) as update:
        return simulate(scenario, model, progress=update)


def cmd_simulate(args: argparse.Namespace) -> int:
    from ..api import load_scenario
    from ..validation.no_slip import contact_gaps, slip_window

    scenario = load_scenario(args.scenario)
    out = writable_dir(args.out or f"results/{scenario.name}-{args.model}")
    with locked(out, what=f"simulate {scenario.name} --model {args.model}"):  # one writer at a time
        summary, tr = _run_into(out, scenario, args.model)
    f = summary["final"]
    settle = summary["settling_time"]
    print(f"{scenario.name} / {args.model}: {scenario.simulation.duration:g} s simulated "
          f"in {tr.info.get('wall_time_s', float('nan')):.2f} s")
    print(f"  final position error {f['position_error']:.3g} m, spin error {f['spin_error']:.3g} "
          f"rad/s, line-of-sight tilt {f['los_tilt_deg']:.2f} deg")
    ctl = summary["controller"]
    wh = summary.get("wheels")
    if wh is None:
        print(f"  law {ctl['law']} ({ctl['path']}); peak torque {summary['max_torque']:.3g} N m")
    else:  # the motors' own torque, and what the shell felt (their reaction and the wheels' gyroscopics)
        w = scenario.wheels
        assert w is not None

        def g(v: float | None, f: str = ".3g") -> str:
            return "n/a" if v is None else format(v, f)

        print(f"  law {ctl['law']} ({ctl['path']}); peak motor torque {g(wh['peak_motor_torque'])} N m "
              f"(stall {w.max_torque:g}), peak torque on the shell {g(summary['max_torque'])} N m; peak "
              f"wheel speed {g(wh['peak_wheel_speed'], '.4g')} rad/s (no-load {w.max_speed:g})")
        print(f"  supply: electrical energy {g(wh['electrical_energy'], '.4g')} J, peak electrical power "
              f"{g(wh['peak_electrical_power'], '.4g')} W (q W + q^2 W0 / T_s a motor, no regeneration; "
              f"a shared supply {g(wh['electrical_energy_shared_bus'], '.4g')} J; the windings' copper loss "
              f"{g(wh['copper_loss'], '.4g')} J); mechanical work {g(wh['mechanical_work'], '.4g')} J")
        sat = wh.get("checks", {}).get("saturation")
        if sat is not None:  # validate fails such a run (a required check); here a warning
            print(f"  {'saturation ok' if sat['holds'] else 'WARNING: saturated'}: {sat['detail']}")
    ly = summary["lyapunov"]
    print(f"  settling time {'never' if settle is None else f'{settle:.2f} s'}"
          + ("" if ly is None else f"; V non-increasing: {ly['non_increasing']}"))
    if "contact" in summary:
        c = summary["contact"]
        slip, util = c["max_slip_speed_after_settle"], c["max_friction_utilization"]
        print(f"  max slip {'n/a' if slip is None else f'{slip:.3g} m/s'} "
              f"{slip_window(c['settle_time'])}, max friction utilization "
              f"{'n/a' if util is None else f'{util:.3f}'}, max penetration "
              f"{c['max_penetration'] * 1e3:.3f} mm" + contact_gaps(c).replace(";", ","))
    if "belief" in summary:  # the law read the estimate: what the robot believes, against the truth
        from ..checks.belief import sentence

        b = summary["belief"]
        print(f"  the robot {sentence(b)}; {b['fixes']} position fixes fused")
    if "max_mu_required" in summary:
        print(f"  max friction coefficient needed to roll: {summary['max_mu_required']:.3f}")
    print(f"  wrote {out}/metrics.json and {out}/trajectory.npz")
    return 0


# what one run writes into its folder: an earlier run's are removed as this one's are written, so
# the folder never holds one run's scenario beside another's results
RESULTS = ("trajectory.npz", "trajectory.json", "metrics.json")
PARTIAL = ("trajectory.partial.npz", "trajectory.partial.json")


def _run_into(out: Path, scenario: Any, model: str) -> tuple[dict[str, Any], Any]:
    """Run ``model`` of ``scenario`` and write its folder ``out``: the scenario, and its
    trajectory and metrics, or the samples before it stopped (a SimulationError, re-raised with
    their path). The folder is left as it was until the run has an outcome (Ctrl-C, or an error
    of the package's own, writes nothing)."""
    from .. import scenario as sc
    from ..api import metrics
    from ..checks import feasibility
    from ..sim.trajectory import write_json

    if (f := feasibility.assess(scenario, model)) is not None and not f.feasible:
        print(f"{scenario.name}: {f.sentence()}", flush=True)  # a finding: the run goes on
    def begin() -> None:  # the earlier run's files gone, this one's scenario in their place
        for name in RESULTS + PARTIAL:
            (out / name).unlink(missing_ok=True)
        (out / "scenario.toml").write_text(sc.to_toml(scenario))

    try:
        tr = run_model(scenario, model)
    except SimulationError as exc:
        begin()
        if exc.partial is not None and len(exc.partial):
            path = exc.partial.save(out / "trajectory.partial.npz")
            n = len(exc.partial)
            exc.args = (f"{exc.args[0]} (the {n} sample{'' if n == 1 else 's'} before it: {path})",)
        raise
    summary = metrics(tr).to_dict()
    begin()
    tr.save(out / "trajectory.npz")
    write_json(out / "metrics.json", summary)
    return summary, tr


def cmd_model(args: argparse.Namespace) -> int:
    from .. import scenario as sc
    from ..sim import model

    scenario = sc.load(args.scenario)
    xml = model.to_xml(scenario)
    if args.out in (None, "-"):
        sys.stdout.write(xml)
    else:
        writable_file(args.out).write_text(xml)
        print(f"wrote {args.out}", file=sys.stderr)
    return 0


def cmd_scenario(args: argparse.Namespace) -> int:
    from .. import scenario as sc

    if args.scenario is None:
        print("built-in scenarios: " + ", ".join(sc.BUILTIN))
        print("print one as a TOML template: spherebot-mj scenario paper-a > my.toml")
        return 0
    sys.stdout.write(sc.to_toml(sc.load(args.scenario), comments=True))
    return 0


def cmd_laws(args: argparse.Namespace) -> int:
    from ..control import law as law_mod
    from ..control import registry

    laws = [registry.resolve(args.law)] if args.law else list(registry.BUILTIN.values())
    for law in laws:
        print(f"{law.name}: {law.summary}")
        claims = ", ".join(law.guarantees)
        print(f"  guarantees: {claims}; spin about the vertical: "
              f"{'parameter ' + law.spin if law.spin else '1 rad/s'}; line of sight: "
              f"{'parameter ' + law.direction if law.direction else 'checks.line_of_sight'}")
        if law.stateful:  # a law with state (control/state.py)
            start = ", ".join(f"{n} = {v:g}" for n, v in zip(law.state_names, law.state0))
            print(f"  state: {start} at the start (held in MuJoCo, integrated with the idealized models)")
        width = max([10, *(len(p.name) for p in law.params)])  # the names in one column
        for p in law.params:
            if p.name in law_mod.BELIEFS and p.default is None:
                print(f"  {p.name:{width}s} believed ({BELIEVED_FROM.get(p.name, 'controller.' + p.name)})")
            else:
                d = "no default: required" if p.default is None else f"default {p.default:g}"
                print(f"  {p.name:{width}s} {d:22s} {p.help}")
    if not args.law:
        print("your own: law = \"path/to/file.py:function\" or \"package.module:function\", "
              "def f(x, y, R, w, p1, ...) -> (t1, t2, t3); see the README")
    return 0


def add(sub: Any) -> None:
    s = sub.add_parser("simulate", help="run one scenario on one model")
    s.add_argument("scenario", help="built-in name ('spherebot-mj scenario' lists them) or a .toml path")
    s.add_argument("--model", choices=MODELS, default="mujoco")
    s.add_argument("--out", help="output folder (default results/<scenario>-<model>)")
    s.set_defaults(func=cmd_simulate)

    m = sub.add_parser("model", help="write the compiled MJCF of a scenario")
    m.add_argument("scenario")
    m.add_argument("--out", help="file to write (default: standard output)")
    m.set_defaults(func=cmd_model)

    laws = sub.add_parser("laws", help="list the control laws and their parameters")
    laws.add_argument("law", nargs="?", help="one law: a built-in name or file.py:function")
    laws.set_defaults(func=cmd_laws)

    t = sub.add_parser("scenario", help="list built-ins, or print one as TOML")
    t.add_argument("scenario", nargs="?")
    t.set_defaults(func=cmd_scenario)
