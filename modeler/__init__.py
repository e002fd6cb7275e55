"""Modeler: scene files (TOML) to a validated Scene, and `compile_scene` to the solver's Model."""
