"""What the computed form's error budget buys, each with a derived bound over the state box:
parameters.py zeroes inertial parameters (and bounds each part's sensitivity to them),
values.py then replaces values of the torque program by constants."""
