"""Real-controller adapters (KUKA RSI, ABB EGM), their wire formats and the safety layer."""
