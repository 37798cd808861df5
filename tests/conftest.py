"""Settings of the test process."""

import os

# One BLAS thread, as the ``seqopt`` command runs (reproducible IPOPT iterates, see
# seqopt.api.limit_blas_threads), for the tests that call the optimiser's modules directly;
# set before numpy or CasADi load their BLAS, inherited by the commands the tests start.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
