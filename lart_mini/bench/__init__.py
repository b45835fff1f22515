"""The bench: experiments (trained variants, interpolation, denoising), speed and FLOPs, the report.

`run_bench` runs every section (`lart-mini bench`); `markdown` writes bench.md from its result.
"""
from .experiments import BUDGETS, run_bench
from .report import markdown, memory_fit

__all__ = ["BUDGETS", "run_bench", "markdown", "memory_fit"]
