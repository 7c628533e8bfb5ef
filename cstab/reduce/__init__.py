"""The memo's economies, shared by every form: joints the dynamics ignore or barely feel, the
per-joint error budget (`--tolerance`, `--max-error`), and pruned coefficients.

Reads the model (cstab.model); the forms read it.
"""
