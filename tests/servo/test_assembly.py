"""One assembly: what a caller adds (observers, secondary tasks, a feature task or a controller) is composed
by build_loop before the loop exists, and a combination that would drop a part is refused by name."""

from __future__ import annotations

import numpy as np
import pytest

import vsredund
from vsredund.build import Parts, build_loop
from vsredund.control import ConstantTwist, ControllerConfig, RedundancyController
from vsredund.errors import ScenarioError


class SideStep:
    def joint_velocity(self, ctx):
        return np.array([0.0, 0.05, 0.0, 0.0, 0.0, 0.0])


def test_extra_secondary_tasks_are_summed_with_the_scenarios():
    loop = build_loop(vsredund.load("paper-case2b"), Parts(secondary_tasks=[SideStep()]))
    kinds = [type(t).__name__ for t in loop.controller.tasks]
    assert kinds == ["ConstantTwist", "SideStep"]


def test_a_controller_instance_where_there_are_secondary_tasks_is_refused_naming_them():
    mine = RedundancyController(ControllerConfig(), [])
    with pytest.raises(
        ScenarioError,
        match=r"paper-case2b\.toml: controller=RedundancyController\(\.\.\.\) replaces the "
        r"controller that would have received the secondary tasks \(ConstantTwist, SideStep\)",
    ):
        vsredund.run("paper-case2b", controller=mine, secondary_tasks=[SideStep()])


def test_a_controller_factory_receives_every_secondary_task():
    seen = []

    def factory(scenario, tasks):
        seen.extend(tasks)
        return RedundancyController(scenario.controller, tasks, check_inputs=False)

    with_factory = vsredund.run("paper-case2b", controller=factory, secondary_tasks=[SideStep()])
    built_in = vsredund.run("paper-case2b", secondary_tasks=[SideStep()])
    assert [type(t) for t in seen] == [ConstantTwist, SideStep]
    np.testing.assert_array_equal(with_factory.trajectory.data, built_in.trajectory.data)


def test_a_controller_instance_runs_alone_where_there_is_no_secondary_task():
    scenario = vsredund.load("paper-case2b").with_(secondary={"velocity": None})
    mine = RedundancyController(ControllerConfig(gain=0.8), [])
    result = vsredund.run(scenario, controller=mine)
    assert result.metrics["converged"] and result.trajectory["gain"][0] == 0.8


def test_a_replacement_for_a_part_the_scenario_names_itself_is_refused(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(tmp_path))
    (tmp_path / "my_parts.py").write_text(
        "from vsredund.control import RedundancyController\n"
        "def make(scenario, tasks):\n    return RedundancyController(scenario.controller, tasks)\n"
    )
    scenario = vsredund.load("paper-case2b").with_(controller={"custom": "my_parts:make"})
    with pytest.raises(
        ScenarioError,
        match=r"names its own controller \(\[controller\] custom = 'my_parts:make'\): "
        r"pass controller= or keep that key, not both",
    ):
        build_loop(scenario, Parts(controller=lambda scenario, tasks: RedundancyController(scenario.controller, tasks)))
    feature = vsredund.load("paper-case2b").with_(controller={"feature_task": "my_parts:make"})
    with pytest.raises(ScenarioError, match=r"names its own feature task"):
        build_loop(feature, Parts(feature_task=object()))  # type: ignore[arg-type]


def test_the_api_hands_on_loop_the_assembled_loop_with_its_observers():
    class Count:
        def __init__(self):
            self.rows = 0

        def on_start(self, info, columns, task):
            pass

        def on_iteration(self, it, row):
            self.rows += 1

        def on_finish(self, trajectory):
            pass

    count, loops = Count(), []
    result = vsredund.run("paper-case2b", observers=[count], on_loop=loops.append)
    (loop,) = loops
    assert loop.observers == [count] and count.rows == len(result.trajectory)
