"""Every stage's config, loaded once from config/*.yaml through the one loader."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from assist.docking.controller import ControllerConfig
from assist.docking.config import EpisodeConfig
from common.config import CONFIG_DIR, load_stage
from common.robot import CameraConfig, WheelchairConfig
from perception.config import PerceptionConfig
from planning.config import PlannerConfig


@dataclass(frozen=True)
class Stack:
    chair: WheelchairConfig
    camera: CameraConfig
    perception: PerceptionConfig
    planner: PlannerConfig
    controller: ControllerConfig
    episode: EpisodeConfig


def load_stack(config_dir: str | Path | None = None) -> Stack:
    d = Path(config_dir or CONFIG_DIR)
    return Stack(load_stage(WheelchairConfig, "wheelchair", d), load_stage(CameraConfig, "camera", d),
                 load_stage(PerceptionConfig, "perception", d), load_stage(PlannerConfig, "planner", d),
                 load_stage(ControllerConfig, "controller", d), load_stage(EpisodeConfig, "episode", d))
