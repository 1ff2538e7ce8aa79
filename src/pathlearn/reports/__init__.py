"""Tables, the paper's reference values, and the demo's report."""

from .paper import PAPER
from .tables import format_beyond_paper, format_beyond_suite, format_table1, format_table2, format_table3, format_true_accuracy

__all__ = ["PAPER", "format_beyond_paper", "format_beyond_suite", "format_table1", "format_table2", "format_table3", "format_true_accuracy"]
