"""wmarl: multi-robot warehouse MARL with the Dual Segmented Reward Model."""

import os

# MKL's conditional numerical reproducibility (read at MKL's first call, so set before any
# torch op): without it MKL picks kernels by the batch of matrices on some CPUs (seen on an AMD
# EPYC, AVX2), so that a network stacked with others gets other bits than alone and packing would
# change results (tests/agents/test_qnet.py). AUTO keeps the CPU's fastest code path.
os.environ.setdefault("MKL_CBWR", "AUTO")

__version__ = "0.1.0"
