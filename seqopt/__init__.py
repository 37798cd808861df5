"""seqopt: start-up schedules for belt conveyors driven at several places along the belt.

Physics after Robinson (2016), *Dynamics of Open and Closed Belt Conveyor Systems
Incorporating Multiple Drives*, PhD thesis, University of Newcastle.
"""

__version__ = "0.1.0"

import os as _os

# One BLAS thread for IPOPT's linear algebra (casadi's bundled OpenBLAS): with more, the
# reductions' order changes from run to run, and on these NLPs the iterates then diverge
# within tens of iterations (measured: 176 against 500 iterations on the same problem).
# One thread makes a solve reproducible; it costs about 10 % per iteration here.
_os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
