"""Workspace-wide pytest configuration."""

import os

# Two cores: keep BLAS / OpenMP from oversubscribing when tests run solvers.
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
