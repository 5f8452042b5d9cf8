"""Scene layer: TOML scene files loaded into plain numpy data for every renderer."""
from .errors import AssetNotFoundError, ConfigError, LrsmError, SceneError
from .loader import load_scene, load_scene_dict, scene_path, shipped_scenes
from .model import Camera, DirectionalLight, Material, Mesh, Scene, SpotLight, Texture

__all__ = [
    "AssetNotFoundError", "ConfigError", "LrsmError", "SceneError",
    "load_scene", "load_scene_dict", "scene_path", "shipped_scenes",
    "Camera", "DirectionalLight", "Material", "Mesh", "Scene", "SpotLight", "Texture",
]
