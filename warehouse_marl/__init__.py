"""wmarl: multi-robot warehouse MARL with the Dual Segmented Reward Model."""

__version__ = "0.1.0"
