"""`pga robot …`: debug commands against a running robot node (sim or real bridge)."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from agent.learn_cli import MAX_VIEWS, whole_number


def add_parser(sub: argparse._SubParsersAction, endpoint: str, robot: str) -> None:
    p = sub.add_parser("robot", help="debug commands against a running robot node")
    p.add_argument("--connect", default=endpoint, help=f"robot node endpoint (default {endpoint})")
    p.add_argument("--robot", default=robot, help="robot name")
    rsub = p.add_subparsers(dest="robot_command", required=True, metavar="ROBOT_COMMAND")
    rsub.add_parser("state", help="print the robot state").set_defaults(func=_state)
    pick = rsub.add_parser("pick", help="pick the object in a box of the camera image")
    pick.add_argument("--box", required=True, help="x1,y1,x2,y2 in pixels")
    pick.add_argument(
        "--handover", action="store_true", help="hand it over instead of putting it back"
    )
    pick.set_defaults(func=_pick)
    cap = rsub.add_parser("capture", help="rotate-and-capture the object on the show spot")
    cap.add_argument(
        "--views",
        type=whole_number(1, MAX_VIEWS),
        default=10,
        help=f"A, the number of views (1 to {MAX_VIEWS})",
    )
    cap.add_argument("--out", default="capture", help="folder for the view images")
    cap.set_defaults(func=_capture)


def _client(args: argparse.Namespace):
    from skills.robot import RobotClient

    return RobotClient(args.robot, [args.connect])


def _state(args: argparse.Namespace) -> int:
    with _client(args) as robot:
        print(json.dumps(robot.state().to_dict(), indent=2))
    return 0


def _parse_box(text: str) -> tuple[int, int, int, int]:
    try:
        x1, y1, x2, y2 = (int(float(v)) for v in text.split(","))
    except ValueError:
        raise SystemExit(f"pga: --box must be x1,y1,x2,y2 in pixels, got {text!r}") from None
    if x2 <= x1 or y2 <= y1:
        raise SystemExit(f"pga: --box {text!r} is empty (need x1 < x2 and y1 < y2)")
    return x1, y1, x2, y2


def _pick(args: argparse.Namespace) -> int:
    from skills.grasp import Grasper
    from skills.proposals import find_table_plane, points_in_box

    box = _parse_box(args.box)
    with _client(args) as robot:
        frame = robot.camera()
        points = points_in_box(frame, box, find_table_plane(frame))
        grasper = Grasper(robot)
        result = grasper.pick(points, scene=frame, progress=print)
        print(f"holding it ({result.plan.kind} grasp, {result.gripper.gap * 1000:.0f} mm wide)")
        if args.handover:
            grasper.hand_over(result)
            print("handed over on the tray")
        else:
            grasper.put_down(result)
            grasper.go_home()
            print("put it back")
    return 0


def _capture(args: argparse.Namespace) -> int:
    from PIL import Image, ImageDraw

    from skills.capture import rotate_and_capture
    from skills.grasp import Grasper
    from skills.proposals import propose

    out = Path(args.out)
    if out.exists() and not out.is_dir():  # found now, not after the robot's work
        raise SystemExit(f"pga: --out {out} is a file: give a folder for the view images")
    with _client(args) as robot:
        show = robot.description().get("show_spot", (0.33, 0.0))
        frame = robot.camera()
        near = [p for p in propose(frame) if math.dist(p.centroid[:2], show) < 0.06]
        if not near:
            print("pga: nothing on the show spot — put an object there first")
            return 2
        prop = min(near, key=lambda p: math.dist(p.centroid[:2], show))
        result = rotate_and_capture(
            Grasper(robot),
            prop.points,
            args.views,
            progress=lambda f, m: print(f"{f:4.0%} {m}"),
            scene=frame,
        )
    out.mkdir(parents=True, exist_ok=True)
    for i, view in enumerate(result.views):
        image = Image.fromarray(view.frame.rgb)
        ImageDraw.Draw(image).rectangle(view.box, outline=(255, 40, 40), width=2)
        image.save(out / f"view_{i:02d}.png")
    print(f"wrote {len(result.views)} views to {out}/")
    return 0
