"""Modeler: scene files (TOML) to a validated Scene, and `compile_scene` to the solver's Model.

Public API:
    load_scene(path, overrides=None) -> Scene     (modeler.scene; validation in modeler.validate)
    compile_scene(scene) -> (Model, CompileInfo)  (modeler.compile; imported lazily, it pulls in
                                                    the solver's numba code)
    SceneError                                     one-line error for every scene problem
"""

from modeler.errors import SceneError
from modeler.scene import Scene, load_scene

__all__ = ["SceneError", "Scene", "load_scene", "compile_scene", "CompileInfo"]


def __getattr__(name):
    if name in ("compile_scene", "CompileInfo"):
        from modeler import compile as _compile

        return getattr(_compile, name)
    raise AttributeError(f"module 'modeler' has no attribute {name!r}")
