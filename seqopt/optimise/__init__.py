"""The optimiser: start schedules (and a stop problem's stop schedules, from steady
running) by direct collocation of the FEM model and IPOPT.

* :mod:`seqopt.optimise.objective`: the objective terms, declared once;
* :mod:`seqopt.optimise.transcription`: the NLP on a mesh that follows the breakpoints;
* :mod:`seqopt.optimise.solve`: the solve-simulate-refine loop and its verification;
* :mod:`seqopt.optimise.output`: the files of ``seqopt optimise``.

The limits are declared in :mod:`seqopt.limits`, shared with the forward check.
"""
