"""SymPy derivation of the levitating-cart model (paper sections 4 to 7).

Modules follow the paper: :mod:`derivation.frames` (section 4, (5.5)), :mod:`derivation.kinematics`
(section 5), :mod:`derivation.newton_euler` (section 6), :mod:`derivation.loads` (section 7),
:mod:`derivation.paper` (the equations exactly as printed, and the check against them) and
:mod:`derivation.crosscheck` (an independent derivation with ``sympy.physics.mechanics``).
CasADi is imported only by the three modules that leave SymPy: :mod:`derivation.to_casadi` (the translator),
:mod:`derivation.export` (the artifacts) and :mod:`derivation.codegen_c` (the C library).
"""
