import pytest
import yaml

from common.config import CONFIG_DIR, read_yaml, to_dict
from common.errors import ConfigError
from planning.config import PlannerConfig, load_planner_config


def test_shipped_config_loads_and_sets_every_field():
    cfg = load_planner_config()
    raw = read_yaml(CONFIG_DIR / "planner.yaml")
    for section, values in raw.items():               # every value in the file reached the dataclass
        got = to_dict(getattr(cfg, section))
        for k, v in values.items():
            assert got[k] == (list(v) if isinstance(v, list) else v), f"{section}.{k}"
    assert cfg.grid.knee_height_m > max(p.z1_m for p in __import__("planning_helpers").CHAIR.parts
                                        if p.name in ("knees", "footrest", "shins"))


@pytest.mark.parametrize("patch, message", [
    ({"grid": {"resolution_m": 0}}, "grid.resolution_m: must be > 0.001"),
    ({"grid": {"knee_height_m": 0.02, "floor_clearance_m": 0.03}}, "grid.knee_height_m: must be above"),
    ({"search": {"planner": "LazyPRM"}}, "search.planner: must be one of"),
    ({"search": {"turning_radius_m": -1}}, "search.turning_radius_m"),
    ({"search": {"check_step_m": 0.05}}, "search.check_step_m: must not exceed grid.resolution_m"),
    ({"timing": {"forward": {"v_max_mps": 0.5}}}, "timing.forward.a_max_mps2: is required"),
    ({"cost": {"cusp_penalty": 1.0}}, "did you mean 'cusp_penalty_m'"),
])
def test_bad_values_name_file_and_field(tmp_path, patch, message):
    p = tmp_path / "planner.yaml"
    p.write_text(yaml.safe_dump(patch))
    with pytest.raises(ConfigError) as e:
        load_planner_config(p)
    assert str(p) in str(e.value) and message in str(e.value)


def test_defaults_without_a_file(tmp_path):
    from common.config import load_stage
    assert load_stage(PlannerConfig, "planner", tmp_path) == PlannerConfig()
