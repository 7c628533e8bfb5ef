"""The mass matrix proven positive definite: a derived lower bound of its smallest eigenvalue over the ranges.

search.py: the branch and bound over the exact expansion (and a serial chain's bound from its link
lengths, and a form's own bound by Weyl); articulated.py: the articulated-body recursion's bound of
a chain of revolute joints, no search; pivots.py: the tip-first pivots' proof; floor.py: the largest
of them, once per robot, the bound a build takes.
"""
