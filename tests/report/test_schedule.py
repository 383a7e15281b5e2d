"""Figure scheduling: each figure planned once, drawn with the arguments its kind takes."""

from pathlib import Path
from types import SimpleNamespace

from spherebot_mj.report import schedule


def test_a_figure_two_sections_show_is_planned_once_in_the_order_asked(tmp_path):
    plan = schedule.Plan()
    assert plan.add("a", "xy_path", tmp_path / "a-xy.png") == tmp_path / "a-xy.png"
    plan.add("a", "errors", tmp_path / "a-errors.png", {"position": 0.1})
    plan.add("b", "xy_path", tmp_path / "b-xy.png")
    plan.add("a", "xy_path", tmp_path / "a-xy.png")  # the slope or floor section, again
    assert [k for k, _, _ in plan.groups["a"]] == ["xy_path", "errors"]
    assert list(plan.groups) == ["a", "b"]


def test_each_kind_is_drawn_with_its_arguments(tmp_path, monkeypatch):
    calls = []

    def recorder(kind):
        return lambda *args: calls.append((kind, args))

    fake = SimpleNamespace(**{k: recorder(k) for k in ("laws_tilt", "mass_study", "errors")})
    monkeypatch.setattr(schedule, "fg", fake)
    plan = schedule.Plan()
    plan.add(schedule.LAWS, "laws_tilt", tmp_path / "laws.png", ["a"], {"a": "los"})
    plan.add("a", "mass_study", tmp_path / "a-mass.png", [{"mass": 1.0}])
    plan.add("a", "errors", tmp_path / "a-errors.png", {"position": 0.1})
    runs = {"paper": "run of a"}
    schedule.draw_all(tmp_path, plan, {"a": runs}, jobs=1)
    assert calls == [("laws_tilt", ({"a": runs}, {"a": "los"}, tmp_path / "laws.png")),
                     ("mass_study", ([{"mass": 1.0}], "a", tmp_path / "a-mass.png")),
                     ("errors", (runs, "a", tmp_path / "a-errors.png", {"position": 0.1}))]
    assert all(isinstance(a[-1] if k == "laws_tilt" else a[2], Path) for k, a in calls)
