"""Real-robot adapters and the safety layer they call once per control cycle."""

from .safety import Action, SafetyConfig, SafetyState, guard, rearm

__all__ = ["Action", "SafetyConfig", "SafetyState", "guard", "rearm"]
