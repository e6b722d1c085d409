"""What the status line shows, as a value updated by the agent's events (no textual here)."""

from __future__ import annotations

from dataclasses import dataclass, replace

from agent.events import Event, GraspResult, MemoryChanged, Motion, Progress, Status


@dataclass(frozen=True)
class StatusView:
    """The robot, the arm, the model, who is speaking and how far the Reminiscence is."""

    robot: str = "starting"  # "starting" | "connected" | "unavailable"
    arm: str = "still"  # "still" | "moving" | "stopped"
    holding: bool = False
    model: str = "ready"  # "loading" | "ready" | "training" | "generic"
    speaker: str = ""
    state: str = "idle"  # the dialogue's state: "idle" | "busy" | "confirming" | "clarifying"
    reminiscence: int = 0  # tables seen so far
    reminiscence_goal: int = 0  # tables the service collects (0: unknown)

    def apply(self, event: Event) -> StatusView:
        """The view after `event` (events that say nothing about the status leave it)."""
        if isinstance(event, Status):
            return replace(
                self,
                state=event.state,
                robot=event.robot,
                speaker=event.speaker or self.speaker,
                reminiscence=max(self.reminiscence, event.reminiscence),
            )
        if isinstance(event, Motion):
            if event.state == "idle":  # a fetch or a look ends with the object put down
                return replace(self, arm="still", holding=False)
            return replace(self, arm="moving" if event.state == "moving" else "stopped")
        if isinstance(event, GraspResult):
            return replace(self, holding=event.ok)
        if isinstance(event, Progress):
            if event.task == "finetune":
                return replace(self, model="ready" if event.fraction >= 1.0 else "training")
            if event.task == "reminiscence" and self.reminiscence_goal:
                seen = round(event.fraction * self.reminiscence_goal)
                return replace(self, reminiscence=max(self.reminiscence, seen))
        if isinstance(event, MemoryChanged) and event.change == "model":
            return replace(self, model="ready")
        return self

    def with_robot_state(self, moving: bool, holding: bool) -> StatusView:
        """The robot's own published state (the truth about the arm and the gripper)."""
        arm = "moving" if moving else ("stopped" if self.arm == "stopped" else "still")
        return replace(self, arm=arm, holding=holding)

    def render(self) -> str:
        """One line of Rich markup."""
        robot_colour = {"connected": "green", "unavailable": "red"}.get(self.robot, "yellow")
        arm_colour = {"moving": "yellow", "stopped": "red"}.get(self.arm, "green")
        model_colour = "green" if self.model == "ready" else "yellow"
        goal = f"/{self.reminiscence_goal}" if self.reminiscence_goal else ""
        parts = [
            f"[{robot_colour}]●[/] robot {self.robot}",
            f"arm [{arm_colour}]{self.arm}[/]",
            "holding something" if self.holding else "hands free",
            f"model [{model_colour}]{self.model}[/]",
            f"speaker [b]{self.speaker or '?'}[/b]",
            f"Reminiscence {self.reminiscence}{goal} tables",
        ]
        if self.state != "idle":
            parts.insert(0, f"[b reverse] {self.state} [/]")
        return "  │  ".join(parts)
