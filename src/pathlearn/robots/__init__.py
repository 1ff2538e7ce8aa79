"""Real-controller adapters (KUKA RSI, ABB EGM): their wire formats (:mod:`.rsi_wire`,
:mod:`.egm_wire`) and the safety layer every adapter calls once per control cycle (:mod:`.safety`)."""

from .safety import Action, SafetyConfig, SafetyState, guard, rearm

__all__ = ["Action", "SafetyConfig", "SafetyState", "guard", "rearm"]
