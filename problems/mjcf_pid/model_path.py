"""Where an MJCF file is found: evoframework/model_path.py (shared with the policy problems)."""

from evoframework.model_path import resolve_model_path

__all__ = ["resolve_model_path"]
