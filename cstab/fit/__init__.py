"""`cstab fit`: a robot's inertial parameters and friction identified from its own recorded motion
(memo, figure 8). Motion logs (motion.py), physically consistent parameters (consistency.py),
the identification (identify.py).

Reads the model, and files for a fitted prior; its result is a robot again, which any form
compiles (log -> fit -> robot).
"""
