"""Analysis of result files: Figures 12-20, summary tables, claims and the report.

Reads only the files of docs/interfaces.md ("result files"); never imports sim, agents or train.

    from warehouse_marl.analysis import load_sweep, summarise, claims, write_report
"""

from warehouse_marl.analysis.claims import claims
from warehouse_marl.analysis.load import AnalysisError, Run, Sweep, load_sweep
from warehouse_marl.analysis.report import analyse, write_report
from warehouse_marl.analysis.summary import Params, Summary, summarise, write_summary

__all__ = [
    "AnalysisError",
    "Params",
    "Run",
    "Summary",
    "Sweep",
    "analyse",
    "claims",
    "load_sweep",
    "summarise",
    "write_report",
    "write_summary",
]
