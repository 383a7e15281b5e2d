"""Mutation check: plant a bug the suite must catch, run the tests that guard it, report.

Each mutation is a one-line change to the core (a wrong sign in a control law, a body/world
mix-up in the angular velocity, a wrong lever in the rolling kinematics, ...), applied to a
copy of the repository, never to this one. A mutation the suite misses is a hole in it.

    python scripts/mutation_check.py [--only NAME]

Last line: ``caught K of N mutations`` (exit 1 if any survived).
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FAST = ["tests/control", "tests/sim/test_ideal.py", "tests/sim/test_closed_loop.py",
        "tests/checks", "tests/test_readme.py"]
WHEELS = ["tests/actuation", "tests/control/test_los_budget.py"]
GROUND = ["tests/test_ground.py", "tests/test_floor.py", "tests/sim/test_ground_step.py"]

# name: (file, original text, mutated text, tests to run)
MUTATIONS = {
    "paper law: wrong sign of the damping": (
        "spherebot_mj/control/paper.py", "    p1 = g * (x * r21 - y * r11) + kv * (w1 - n1)",
        "    p1 = g * (x * r21 - y * r11) - kv * (w1 - n1)", FAST),
    "paper law: wrong sign of the position feedback": (
        "spherebot_mj/control/paper.py", "    p2 = g * (x * r22 - y * r12) + kv * (w2 - n2)",
        "    p2 = g * (-x * r22 - y * r12) + kv * (w2 - n2)", FAST),
    "los law: wrong sign in the outer loop": (
        "spherebot_mj/control/los.py", "    ur = g * pi - 2.0 * sigma * ar + h * ai",
        "    ur = g * pi - 2.0 * sigma * ar - h * ai", FAST),
    "los law: no mass in the computed torque": (
        "spherebot_mj/control/los.py", "    mr2 = mass * radius * radius",
        "    mr2 = 0.0 * mass * radius * radius", FAST),
    "angular velocity: world frame taken for body frame": (
        "spherebot_mj/measures.py", '''    return np.einsum("...ij,...j->...i"''',
        '''    return np.einsum("...ji,...j->...i"''', FAST),
    "callback: body angular velocity read as world": (
        "spherebot_mj/sim/callback.py",
        "            t1, t2, t3 = law(d.time, x, y, so3.quat_entries(qw, qx, qy, qz), (w1, w2, w3), values,",
        "            t1, t2, t3 = law(d.time, x, y, so3.quat_entries(qw, qx, qy, qz), "
        "tuple(so3.quat_to_matrix([qw, qx, qy, qz]) @ [w1, w2, w3]), values,",
        ["tests/sim/test_closed_loop.py", "tests/control/test_compiled.py"]),
    "rolling kinematics: wrong lever": (
        "spherebot_mj/sim/ideal.py", "                r * (w1 * r21 + w2 * r22 + w3 * r23),",
        "                0.9 * r * (w1 * r21 + w2 * r22 + w3 * r23),", FAST),
    "rolling dynamics: contact torque dropped": (
        "spherebot_mj/sim/ideal.py", "    return 0.0 if model == \"paper\" else scenario.robot.mass",
        "    return 0.0", FAST),
    "initial state: rolling velocity of the wrong sign": (
        "spherebot_mj/sim/model.py", "    v0 = lever * np.array([o2 * n3 - o3 * n2,",
        "    v0 = -lever * np.array([o2 * n3 - o3 * n2,", ["tests/sim"]),
    # the rules of issue #18: a failing law never passes, no stale result, slip over the whole run
    "compiled callback: a law's failure ignored (single run)": (
        "spherebot_mj/sim/closed_loop.py", "        if use_compiled and userdata[status]:",
        "        if False and use_compiled and userdata[status]:", ["tests/test_law_failures.py"]),
    "compiled callback: a law's failure ignored (batched engine)": (
        "spherebot_mj/sim/batch_health.py", "        if self.status is None:\n            return\n",
        "        if True:\n            return\n", ["tests/test_law_failures.py"]),
    "idealized models: the law's output unchecked": (
        "spherebot_mj/control/answer.py", "    tau = three_torques(out)\n    if tau is None and strict:",
        "    tau = tuple(out) if out is not None and len(out) == 3 else out\n    if tau is None and strict:",
        ["tests/test_law_failures.py"]),
    "idealized models: no bound on the solver's work": (
        "spherebot_mj/sim/ideal.py", "            if steps > budget * (solver.t + 0.5):",
        "            if False and steps > budget * (solver.t + 0.5):", ["tests/test_law_failures.py"]),
    "stale law: the cache keyed by its name, not its code": (
        "spherebot_mj/control/registry.py", '    key = ("code", where, func, sha, contract)',
        '    key = ("code", where, func, "", contract)', ["tests/control/test_registry.py"]),
    "stale result: the package's source left out of the digest": (
        "spherebot_mj/validation/study.py",
        'PINNED = ("spherebot_mj", "spherebot_mj_source", "mujoco", "numpy", "scipy")',
        'PINNED = ("spherebot_mj", "mujoco", "numpy", "scipy")', ["tests/validation/test_study.py"]),
    "slip window: the start of the run ignored again": (
        "spherebot_mj/checks/metrics.py", "        after = tr.t >= min(settle, tr.t[-1])",
        "        after = tr.t >= min(max(settle, 0.1), tr.t[-1])", ["tests/checks"]),
    "contact: any sample without contact called airborne": (
        "spherebot_mj/checks/metrics.py",
        "    return longest, bool(longest > AIRBORNE_TIME_CONSTANTS * timeconst)",
        "    return longest, True", ["tests/checks"]),
    # the reaction wheels of issue #20: the drive, the motor, the shell's reaction, the budget
    "drive: the gyroscopic compensation of the wrong sign": (
        "spherebot_mj/actuation/wheels_math.py", "    b1 = t1 + comp * ((w2 * h3 - w3 * h2) - f1)",
        "    b1 = t1 - comp * ((w2 * h3 - w3 * h2) - f1)", WHEELS),
    "motor: no back-EMF": (
        "spherebot_mj/actuation/wheels_math.py",
        "        return min(max(gain * v + bias * W, -limit), limit)",
        "        return min(max(gain * v, -limit), limit)", WHEELS),
    "shell: the wheels' gyroscopic reaction of the wrong sign": (
        "spherebot_mj/actuation/wheels_math.py", "    s1 = -(w2 * h3 - w3 * h2)",
        "    s1 = (w2 * h3 - w3 * h2)", WHEELS),
    "shell: the bearings' friction of the wrong sign": (
        "spherebot_mj/actuation/wheels_math.py", "        n = q[i] - p[o + 7] * W[i]",
        "        n = q[i] + p[o + 7] * W[i]", WHEELS),
    # the wheels' checks of issue #25: an energy term of the wrong sign, a momentum leak of 5e-3 N m s
    # (the old tolerances, 181 J with a rough law and 0.03 N m s, let both through)
    "energy balance: the bearings' friction tallied with the wrong sign": (
        "spherebot_mj/control/compiled.py",
        "(qi - u[{k} + 1 + {W} * i + 7] * v[6 + i])", "(qi + u[{k} + 1 + {W} * i + 7] * v[6 + i])",
        WHEELS),
    "momentum: a leak of 5e-3 N m s (damping on a wheeled ball's free joint)": (
        "spherebot_mj/actuation/wheels.py", '    body = spec.body("spherebot")\n',
        '    body = spec.body("spherebot")\n    spec.joint("root").damping = [2e-4, 0.0, 0.0]\n',
        ["tests/actuation/test_wheels.py::test_mujoco_keeps_the_momentum_to_its_measured_tolerance_with_the_"
         "motors_working"]),
    "wheel limit: judged at the no-load speed, which a wheel never reaches": (
        "spherebot_mj/actuation/motors.py", "NEAR_NO_LOAD = 0.95", "NEAR_NO_LOAD = 1.0", WHEELS),
    "los-budget: the momentum bound ignored": (
        "spherebot_mj/control/los_budget.py", "    iu = (iu + i_h + abs(iu - i_h)) * 0.5",
        "    iu = iu + 0.0 * i_h", WHEELS),
    "slope: gravity's moment about the contact point of the wrong sign": (
        "spherebot_mj/ground.py", "    moment = (-mgr * (r11 * n2 - r21 * n1),",
        "    moment = (mgr * (r11 * n2 - r21 * n1),", GROUND),
    "patch: the shell's friction decides the contact (no priority for the floor)": (
        "spherebot_mj/sim/model.py", "            geom.priority = 1",
        "            geom.priority = 0", GROUND),
    "patch: the floor's friction never set under the ball": (
        "spherebot_mj/sim/patches.py",
        "                friction[0] = under",
        "                friction[0] = mu", GROUND),
    "patch: the contact filter held (no friction set under the ball inside mj_step)": (
        "spherebot_mj/sim/ground_step.py", "                t[HOLD] = 0.0",
        "                t[HOLD] = 1.0", GROUND),
    "los-slope: gravity's moment fed forward with the wrong sign": (
        "spherebot_mj/control/los_slope.py", "    return (t1 + mgr * (r11 * n2 - r21 * n1),",
        "    return (t1 - mgr * (r11 * n2 - r21 * n1),", ["tests/control/test_los_slope.py"]),
    "los-slope: the line of sight's x part left in the world's frame": (
        "spherebot_mj/control/los_slope.py", "    s13 = q11 * r13 + q21 * r23 + q31 * r33",
        "    s13 = r13", ["tests/control/test_los_slope.py"]),
    "bump: the caps sunk to the floor (centre R below it, not R - h)": (
        "spherebot_mj/sim/model.py", "pos=[foot[k] + (h - radius) * n[k] for k in range(3)],",
        "pos=[foot[k] - radius * n[k] for k in range(3)],", GROUND),
    "bump: the climbing torque taken as a step's (the cap's radius ignored)": (
        "spherebot_mj/ground.py", "    c = (radius + bump_radius - height) / (radius + bump_radius)",
        "    c = (radius - height) / radius", GROUND),
    "step: the climbing torque's lever cos theta for sin theta": (
        "spherebot_mj/ground.py", "    return weight_lever * math.sqrt(1.0 - c * c)",
        "    return weight_lever * c", GROUND),
}


def run(name: str, spec: tuple, tmp: Path) -> bool:
    """True when the mutation is caught (some test fails)."""
    file, old, new, tests = spec
    work = tmp / "repo"
    if work.exists():
        shutil.rmtree(work)
    shutil.copytree(ROOT, work, ignore=shutil.ignore_patterns(".git", ".venv", "results", "__pycache__"))
    path = work / file
    text = path.read_text()
    if text.count(old) != 1:
        raise SystemExit(f"{name}: the original line is not in {file} exactly once; update the script")
    path.write_text(text.replace(old, new))
    try:
        res = subprocess.run([sys.executable, "-m", "pytest", "-q", "-x", "-n", "2", "-p", "no:cacheprovider",
                              *tests], cwd=work, capture_output=True, text=True, timeout=300)
    except subprocess.TimeoutExpired:
        return True  # a test that hangs on the mutant is a test that fails on it
    return res.returncode != 0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--only", help="run the mutations whose name contains this")
    args = ap.parse_args()
    chosen = {k: v for k, v in MUTATIONS.items() if not args.only or args.only in k}
    caught = 0
    with tempfile.TemporaryDirectory() as tmp:
        for name, spec in chosen.items():
            ok = run(name, spec, Path(tmp))
            caught += ok
            print(f"{'caught  ' if ok else 'SURVIVED'}  {name}", flush=True)
    print(f"caught {caught} of {len(chosen)} mutations")
    sys.exit(0 if caught == len(chosen) else 1)


if __name__ == "__main__":
    main()
