"""The rails: uniform, or rippled along the track (magnet pitch and joints, section 7 of the levitation law).

The exported functions carry the rails' ripple terms whatever their amplitudes (the amplitudes are entries of
``p``: ``levitation.ripple_amplitude``, ``levitation.joint_depth``), which makes ``cart_ode`` about half again as
long (1,776 SX instructions against 1,279) and its second derivatives more than twice (an RK4 stage's Hessian
19,202 against 8,347). The ripple's terms are products with those amplitudes, so an expression built with the
amplitudes the constant 0 loses them as CasADi builds it (it drops products with a constant zero). The
optimiser's phases and the simulator's segments are built that way over a uniform rail (the default):
:func:`is_uniform` says which rail a configuration has, :func:`model_parameters` gives the parameter vector to
build with.
"""

from __future__ import annotations

import casadi as ca

from catapult.contract.schema import RIPPLE_AMPLITUDES
from catapult.model.parameters import P_NAMES, CatapultConfig

__all__ = ["RIPPLE_AMPLITUDES", "is_uniform", "model_parameters"]


def is_uniform(config: CatapultConfig) -> bool:
    """Whether the configuration's rails are uniform (every one of :data:`RIPPLE_AMPLITUDES` zero).

    Parameters
    ----------
    config : CatapultConfig
        The catapult.
    """
    lev = config.levitation
    return all(float(getattr(lev, name.split(".", 1)[1])) == 0.0 for name in RIPPLE_AMPLITUDES)


def model_parameters(p: ca.SX, uniform: bool) -> ca.SX:
    """The model parameter vector to build an expression with: ``p`` itself, or over a uniform rail ``p`` with
    the :data:`RIPPLE_AMPLITUDES` replaced by the constant 0 (the ripple's terms then vanish from the expression).

    Parameters
    ----------
    p : casadi.SX
        The symbolic parameter vector, in the order of ``P_NAMES``.
    uniform : bool
        The rails are uniform.
    """
    if not uniform:
        return p
    return ca.vertcat(*(0 if name in RIPPLE_AMPLITUDES else p[k] for k, name in enumerate(P_NAMES)))
