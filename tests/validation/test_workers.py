"""How many worker processes validate starts, and whether the main script allows any."""

import subprocess
import sys
import textwrap

import pytest

from spherebot_mj.validation import study, workers


def test_workers_are_never_more_than_the_runs_or_the_cpus():
    cpus = workers.cpus()
    assert workers.capped(1000, 10**6) == cpus
    assert workers.capped(1000, 3) == min(3, cpus)
    assert workers.capped(2, 1) == 1 and workers.capped(1, 50) == 1
    assert workers.capped(1000, 0) == 1


CALL = "from spherebot_mj.validation import workers\n"


@pytest.mark.parametrize(("script", "found"), [
    ("print(workers.unguarded_call())", 2),  # a plain script: the line of the call
    ("def main():\n    print(workers.unguarded_call())\nmain()", 4),  # through a function
    ("if __name__ == '__main__':\n    print(workers.unguarded_call())", None),
    ("def main():\n    print(workers.unguarded_call())\nif '__main__' == __name__:\n    main()", None),
    ("if __name__ == '__main__':\n    pass\nprint(workers.unguarded_call())", 4),  # after it
    ("if __name__ != '__main__':\n    pass\nelse:\n    print(workers.unguarded_call())", 5),
])
def test_a_call_outside_the_main_guard_is_found(tmp_path, script, found):
    path = tmp_path / "script.py"
    path.write_text(CALL + script + "\n")
    res = subprocess.run([sys.executable, str(path)], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == ("None" if found is None else f"script.py:{found}")


def test_without_a_script_there_is_nothing_to_re_run():
    res = subprocess.run([sys.executable, "-c", CALL + "print(workers.unguarded_call())"],
                         capture_output=True, text=True, timeout=120)
    assert res.stdout.strip() == "None", res.stderr


def test_a_package_main_is_not_re_run_but_a_module_is(tmp_path):
    """As multiprocessing.spawn does: ``python -m pkg`` (pkg/__main__.py, as ``python -m
    spherebot_mj.cli``) is never re-run in a worker; ``python -m mod`` is."""
    (tmp_path / "pkg").mkdir()
    (tmp_path / "pkg" / "__init__.py").write_text("")
    (tmp_path / "pkg" / "__main__.py").write_text(CALL + "print(workers.unguarded_call())\n")
    (tmp_path / "mod.py").write_text(CALL + "print(workers.unguarded_call())\n")
    for module, expected in (("pkg", "None"), ("mod", "mod.py:2")):
        res = subprocess.run([sys.executable, "-m", module], cwd=tmp_path, capture_output=True, text=True,
                             timeout=120)
        assert res.stdout.strip() == expected, res.stderr


def test_an_unguarded_call_runs_in_this_process_with_a_note(tmp_path):
    path = tmp_path / "plain.py"
    path.write_text(textwrap.dedent("""
        from spherebot_mj.validation import study
        print(study.workers_for(8, 100, print))
    """))
    res = subprocess.run([sys.executable, str(path)], capture_output=True, text=True, timeout=120)
    note, n = res.stdout.strip().split("\n")
    assert n == "1" and note.startswith("note: plain.py:3 calls validate outside")
    assert study.workers_for(8, 100, print) == workers.capped(8, 100)  # pytest's own: no script to re-run
