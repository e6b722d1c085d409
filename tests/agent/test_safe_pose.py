"""A restart finds the arm where the dead agent left it: `Agent.safe_pose` puts down what it
holds and goes home, even from down at the grasp (crash trial 41: killed between closing the
gripper and the lift)."""

from __future__ import annotations

import math
from collections.abc import Iterator
from types import SimpleNamespace

import numpy as np
import pytest

from agent.core import Agent
from skills.grasp import Grasper
from skills.robot import RobotClient


class Killed(Exception):
    """The agent process dying, here: nothing after it runs."""


@pytest.fixture(scope="module")
def robot(sim_node) -> Iterator[RobotClient]:
    with RobotClient(connect=[sim_node.endpoint]) as c:
        c.wait_until_ready(30)
        yield c


def _restarted_agent(robot: RobotClient) -> SimpleNamespace:
    """What `safe_pose` uses of a freshly started agent: a new grasper on the same robot."""
    agent = SimpleNamespace(
        robot=robot, grasper=Grasper(robot), bus=SimpleNamespace(publish=lambda _e: None), turn=0
    )
    agent._wait_still = lambda: Agent._wait_still(agent)  # type: ignore[arg-type]
    return agent


def test_restart_with_the_object_gripped_at_the_table_puts_it_on_the_tray(
    robot: RobotClient, monkeypatch
) -> None:
    from skills.proposals import propose

    robot.sim_reset("sparse", 70_041)  # the crash harness's teach of trial 41
    robot.sim_place("book_10", spot="show")
    frame = robot.camera()
    prop = min(propose(frame), key=lambda p: math.dist(p.centroid[:2], (0.33, 0.0)))
    close = robot.close_gripper

    def close_and_die():
        close()
        raise Killed

    monkeypatch.setattr(robot, "close_gripper", close_and_die)
    with pytest.raises(Killed):
        Grasper(robot).pick(prop.points, scene=frame)
    monkeypatch.undo()
    state = robot.state()
    assert state.holding and state.tcp_pos[2] < 0.06, "the book gripped, down at the table"

    agent = _restarted_agent(robot)
    said = Agent.safe_pose(agent)  # type: ignore[arg-type]

    assert said == "I was holding something when I started, so I put it on the tray."
    state = agent._wait_still()  # robot/state trails the last reply by up to a publication
    home = robot.description()["home"]
    assert not state.holding and not state.moving
    assert float(np.max(np.abs(np.subtract(state.q, home)))) < 0.05
    book = {o["name"]: o for o in robot.sim_objects()}["book_10"]
    assert not book["held"]
    assert math.dist(book["pos"][:2], agent.grasper.handover[:2]) < 0.08, "on the tray"


def test_a_node_that_is_back_but_slow_to_answer_gets_a_moment(monkeypatch) -> None:
    """Resumed after hanging, a node may miss its first queries; the recovery waits for it
    (a few seconds) instead of telling the person the robot is gone."""
    import agent.core as core
    from skills.robot import RobotUnavailable

    monkeypatch.setattr(core, "RECOVERY_RETRY_S", 0.01)
    calls = []

    def safe_pose():
        calls.append(1)
        if len(calls) < 3:
            raise RobotUnavailable("robot node 'sim' is not answering")
        return None

    agent = SimpleNamespace(robot=SimpleNamespace(alive=True), robot_lost=None,
                            _needs_recovery=True, safe_pose=safe_pose)  # fmt: skip
    assert Agent.ensure_robot(agent) is None  # type: ignore[arg-type]
    assert len(calls) == 3 and agent._needs_recovery is False
    # a node that is gone for good still fails, once the grace is over
    calls.clear()
    monkeypatch.setattr(core, "RECOVERY_GRACE_S", 0.05)
    agent._needs_recovery = True
    agent.safe_pose = lambda: (_ for _ in ()).throw(RobotUnavailable("not answering"))
    with pytest.raises(RobotUnavailable):
        Agent.ensure_robot(agent)  # type: ignore[arg-type]
    assert agent._needs_recovery is True


def test_a_robot_that_is_back_is_used_before_the_back_callback_ran() -> None:
    """The client marks the node alive before it calls the agent's listener: a turn in
    between must not be told the robot is lost (a race the fault tests hit 1 run in 3)."""
    from skills.robot import RobotUnavailable

    agent = SimpleNamespace(robot=SimpleNamespace(alive=True), robot_lost="stopped answering",
                            _needs_recovery=True, safe_pose=lambda: None)  # fmt: skip
    assert Agent.ensure_robot(agent) is None  # type: ignore[arg-type]
    assert agent._needs_recovery is False
    agent.robot.alive = False  # gone: refused, whatever the flag says
    agent.robot_lost = None
    with pytest.raises(RobotUnavailable):
        Agent.ensure_robot(agent)  # type: ignore[arg-type]
    # a robot without a liveliness view: the agent's own flag decides
    agent.robot = SimpleNamespace()
    agent.robot_lost = "stopped answering"
    with pytest.raises(RobotUnavailable):
        Agent.ensure_robot(agent)  # type: ignore[arg-type]


def test_a_robot_whose_link_flaps_is_waited_for_a_moment(monkeypatch) -> None:
    """A node resumed after hanging: its old link is torn down just after it is back, so its
    token goes and returns within milliseconds. A turn in that gap waits instead of telling
    the person the robot is gone; a robot gone for longer is refused at once."""
    import threading
    import time

    import agent.core as core
    from skills.robot import RobotUnavailable

    robot = SimpleNamespace(alive=False, lost_at=time.monotonic())
    agent = SimpleNamespace(robot=robot, robot_lost=None, _needs_recovery=False)
    threading.Timer(0.2, lambda: setattr(robot, "alive", True)).start()
    t0 = time.monotonic()
    assert Agent.ensure_robot(agent) is None  # type: ignore[arg-type]
    assert 0.15 < time.monotonic() - t0 < core.RECONNECT_GRACE_S

    robot.alive, robot.lost_at = False, time.monotonic() - core.RECONNECT_GRACE_S - 1.0
    t0 = time.monotonic()
    with pytest.raises(RobotUnavailable):
        Agent.ensure_robot(agent)  # type: ignore[arg-type]
    assert time.monotonic() - t0 < 0.1  # gone for a while: no wait

    monkeypatch.setattr(core, "RECONNECT_GRACE_S", 0.2)
    robot.lost_at = time.monotonic()  # just gone, and it does not come back
    with pytest.raises(RobotUnavailable):
        Agent.ensure_robot(agent)  # type: ignore[arg-type]
