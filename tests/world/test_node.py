"""The sim robot node in its own process, over loopback Zenoh, through RobotClient."""

from __future__ import annotations

import json
import threading
import time

import numpy as np
import pytest

from agent.simproc import free_port, start_sim
from skills import protocol as P
from skills.motion import ArmKinematics, plan_joint_move, plan_pose_move, top_down_rotation
from skills.robot import MotionStopped, RobotClient, RobotError, RobotUnavailable
from world.description import VELOCITY_LIMITS


@pytest.fixture(scope="module")
def client(sim_node):
    with RobotClient(connect=[sim_node.endpoint]) as c:
        c.wait_until_ready(30)
        yield c


def test_state_is_published_at_30hz_and_queryable(client: RobotClient) -> None:
    stamps: list[float] = []
    sub = client.session.declare_subscriber(
        client.keys.state, lambda s: stamps.append(time.monotonic())
    )
    time.sleep(1.5)
    sub.undeclare()
    rate = (len(stamps) - 1) / (stamps[-1] - stamps[0])
    assert rate >= 30.0, f"robot/state at {rate:.1f} Hz"
    state = client.state()
    assert len(state.q) == 6 and state.gripper_gap == pytest.approx(0.1116, abs=1e-3)
    assert client.latest_state() is not None and client.alive


def test_camera_frame(client: RobotClient) -> None:
    frame = client.camera()
    assert frame.rgb.shape == (480, 640, 3) and frame.depth.shape == (480, 640)
    assert frame.intrinsics.width == 640
    valid = frame.depth[frame.depth > 0]
    assert 0.5 < np.median(valid) < 1.5, "the table is about a metre from the camera"
    assert frame.T_world_camera[2, 3] == pytest.approx(0.95, abs=1e-6)


def test_trajectory_runs_within_velocity_limits(client: RobotClient) -> None:
    kin = ArmKinematics(client.description())
    q0 = np.array(client.state().q)
    target = np.array([0.33, -0.10, 0.25])
    traj = plan_pose_move(kin, q0, target, top_down_rotation(0.3))
    result = client.execute(traj)
    state = client.state()
    assert np.linalg.norm(np.array(state.tcp_pos) - target) < 0.005
    assert result.max_tracking_error < 0.1
    assert np.all(np.array(result.max_speed) <= np.array(VELOCITY_LIMITS)), result.max_speed
    back = plan_joint_move(np.array(state.q), q0, kin.limits)
    client.execute(back)
    assert np.abs(np.array(client.state().q) - q0).max() < 0.01


def test_the_state_asked_for_on_an_answer_is_the_state_it_answered_with(client) -> None:
    # Fast mode publishes at 30 Hz of wall time, many sim steps apart: an answer to a motion
    # must not be followed by a state from before it (the grasp checks where the TCP ended).
    kin = ArmKinematics(client.description())
    q0 = np.array(client.state().q)
    for target in ([0.33, -0.10, 0.25], [0.40, 0.10, 0.20]):
        q = np.array(client.state().q)
        result = client.execute(plan_pose_move(kin, q, np.array(target), top_down_rotation(0.0)))
        state = client.state()
        assert not state.moving
        assert np.array(state.q) == pytest.approx(np.array(result.q), abs=1e-9)
    grip = client.close_gripper()
    assert client.state().gripper_gap == pytest.approx(grip.gap, abs=1e-9)
    client.open_gripper()
    client.execute(plan_joint_move(np.array(client.state().q), q0, kin.limits))


def test_the_same_table_shows_the_same_frames_whatever_came_before(client) -> None:
    client.sim_reset("cluttered", 3)
    first = client.camera().depth
    for _ in range(3):
        client.camera()  # other frames in between: the noise generator moves on
    client.sim_reset("sparse", 2)
    client.camera()
    client.sim_reset("cluttered", 3)
    assert np.array_equal(client.camera().depth, first)


def test_gripper_open_close(client: RobotClient) -> None:
    closed = client.close_gripper()
    assert closed.gap < 0.002 and not closed.holding
    assert closed.q == pytest.approx(0.78, abs=0.02)
    opened = client.open_gripper()
    assert opened.gap == pytest.approx(0.1116, abs=0.001)
    with pytest.raises(RobotError, match="within"):
        client.gripper("move", q=3.0)


def test_stop_during_a_trajectory(client: RobotClient, sim_node) -> None:
    kin = ArmKinematics(client.description())
    q0 = np.array(client.state().q)
    far = plan_pose_move(kin, q0, np.array([0.30, 0.25, 0.20]), top_down_rotation(0.0))
    stopper = threading.Timer(0.05, client.stop)
    stopper.start()
    with pytest.raises(MotionStopped, match="stopped"):
        client.execute(far)
    time.sleep(0.3)  # the arm brakes
    a = np.array(client.state().q)
    time.sleep(0.3)
    b = np.array(client.state().q)
    assert np.abs(a - b).max() < 0.01, "after stop the arm holds still"
    client.execute(plan_joint_move(b, q0, kin.limits))


def test_sim_place_and_reset(client: RobotClient) -> None:
    laid = client.sim_reset("sparse", 4)
    assert laid["problems"] == [] and 3 <= len(laid["objects"]) <= 5
    on_table = {o["name"] for o in client.sim_objects() if o["on_table"]}
    assert on_table == set(laid["objects"])
    placed = client.sim_place("pill_bottle_03", spot="show")
    assert placed["on_table"]
    assert np.hypot(placed["pos"][0] - 0.33, placed["pos"][1]) < 0.01
    with pytest.raises(RobotError, match="pill_bottle_03"):
        client.sim_place("pill_botle_03", spot="show")
    with pytest.raises(RobotError, match="cluttered"):
        client.sim_reset("messy", 1)


def test_placing_on_a_spot_moves_aside_what_reaches_into_it(client: RobotClient) -> None:
    # A glasses case 9 cm from the show spot, lying along x: its centre is far, its end
    # (8.5 cm from the centre) lies under the spot. The bottle put there must stand upright.
    client.sim_reset("sparse", 4)
    client.sim_place("glasses_case_02", pose=(0.42, 0.0, 0.0))
    client.sim_place("pill_bottle_03", spot="show")
    objects = {o["name"]: o for o in client.sim_objects()}
    assert not objects["glasses_case_02"]["on_table"], "the case was moved aside"
    w, x, y, _z = objects["pill_bottle_03"]["quat"]
    assert abs(w) > 0.995 and np.hypot(x, y) < 0.05, "the bottle stands upright"
    # Something clear of the spot stays where it is.
    client.sim_place("glasses_case_02", pose=(0.33, 0.16, 0.0))
    client.sim_place("pill_bottle_03", spot="show")
    assert {o["name"]: o for o in client.sim_objects()}["glasses_case_02"]["on_table"]


GARBAGE = [b"", b"not json", b"\xff\xfe\x00", b"[1, 2, 3]", b'{"command": 5}',
           b'{"times": "x"}', b'{"name": {"a": 1}}', b'{"kind": null, "seed": "s"}',
           json.dumps({"times": [0, 1], "positions": [[0] * 6, [9] * 6],
                       "velocities": [[0] * 6, [0] * 6]}).encode(),
           b"x" * 5_000_000]  # fmt: skip


def test_garbage_on_every_key_gets_an_error_and_the_node_keeps_running(client, sim_node) -> None:
    keys = P.Keys()
    commands = [keys.trajectory, keys.gripper, keys.sim_place, keys.sim_reset]
    for key in commands:
        for junk in GARBAGE:
            if key == keys.sim_reset and junk == b"":
                continue  # an empty reset is a valid request (defaults)
            replies = list(client.session.get(key, payload=junk, timeout=10))
            assert len(replies) == 1, (key, junk[:20])
            assert replies[0].err is not None, (key, junk[:20])
            assert "error" in json.loads(replies[0].err.payload.to_bytes())
    for key in [keys.state, keys.camera, keys.description, keys.sim_objects, keys.stop]:
        replies = list(client.session.get(key, payload=b"\x00garbage", timeout=10))
        assert len(replies) == 1, key
    assert sim_node.proc.poll() is None
    assert client.state().time > 0


def test_killed_node_gives_a_clear_error_within_2s(tmp_path) -> None:
    node = start_sim("--fast", robot="victim", log_dir=tmp_path)
    with RobotClient(robot="victim", connect=[node.endpoint]) as c:
        c.wait_until_ready(30)
        assert c.alive
        node.kill()
        t0 = time.monotonic()
        with pytest.raises(
            RobotUnavailable, match=r"'victim' is not answering on tcp/127.0.0.1:.*pga sim"
        ):
            c.state()
        assert time.monotonic() - t0 < 2.0
        deadline = time.monotonic() + 2.0
        while c.alive and time.monotonic() < deadline:
            time.sleep(0.05)
        assert not c.alive, "the liveliness token disappears with the node"


def test_no_node_at_all(tmp_path) -> None:
    with RobotClient(robot="nobody", connect=[f"tcp/127.0.0.1:{free_port()}"]) as c:
        t0 = time.monotonic()
        with pytest.raises(RobotUnavailable, match="is `pga sim` running"):
            c.state()
        assert time.monotonic() - t0 < 2.5
