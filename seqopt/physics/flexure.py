"""Flexure resistance of belt and bulk load between idlers (eq 4.62).

Robinson (2016) section 4.2.6: the thesis "portrays the flexure as a full-weight
percentage" (text before eq 4.61) and so does this module. The dynamic model switches
it on with the velocity ramp (:mod:`seqopt.physics.ramp`).
"""

from __future__ import annotations


def flexure_force_weight_fraction_N(weight_N, weight_fraction):
    """Flexure drag as a fraction of the supported weight (the thesis's implementation).

    The thesis "portrays the flexure as a full-weight percentage" (text before eq 4.61).
    RHS-safe.

    Parameters
    ----------
    weight_N : float or array or casadi symbol
        Weight of belt and bulk load carried by the element (N).
    weight_fraction : float
        Flexure drag per unit weight (dimensionless), e.g. 0.01 for 1 %.

    Returns
    -------
    force_N
        Full-speed flexure drag magnitude (N).
    """
    return weight_fraction * weight_N

