"""`cstab simulate`: closed-loop tracking with a form as the inverse system (closed_loop.py),
rendered as text, CSV, JSON or a plot (render.py)."""
