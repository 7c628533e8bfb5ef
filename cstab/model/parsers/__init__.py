"""Robot descriptions read into the model: URDF files checked as Pinocchio will read them
(`urdf.py`), and the memo's built-in rod models written as URDF (`rods.py`)."""
