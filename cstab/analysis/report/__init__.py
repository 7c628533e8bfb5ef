"""`cstab report`: figure 7 of the memo measured on a robot (measure.py), rendered as text,
markdown, CSV or a plot (render.py)."""
