"""Rolling resistance of the elastic–plastic spring type (EPSD, Ai et al. 2011 type C).

The relative rolling rotation Δθ_r = (ω_i − ω_p)_t dt (its tangent-plane part) loads a rotational
spring M_r ← M_r − k_r Δθ_r on sphere i (−M_r on the partner), capped at |M_r| <= μ_r R* f_n.
The stiffness is LIGGGHTS ``epsd2``'s k_r = k_t R*² (docs/theory.md#rolling-resistance) and, like
LIGGGHTS epsd2,
there is no rolling dashpot. The spring reuses the incremental machinery of
:mod:`own_solver.tangential` (carry into the new frame, rescale when shrinking, cap, slip loss).
Once fully mobilised it gives the type-A answers: a sphere rolling on flat ground decelerates at
5/7 μ_r g and stops after 7 v₀²/(10 μ_r g).
"""

from __future__ import annotations


def rolling_stiffness(tangential_stiffness, effective_radius):
    """k_r = k_t R*² (N m/rad), LIGGGHTS epsd2."""
    return tangential_stiffness * effective_radius**2


def rolling_moment_cap(rolling_friction, effective_radius, normal_force):
    """|M_r| <= μ_r R* f_n (f_n the contact normal force, >= 0)."""
    return rolling_friction * effective_radius * normal_force
