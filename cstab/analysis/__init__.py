"""What cstab measures about the forms it compiles: the report (figure 7 and a recommendation),
closed-loop simulation (figures 4, 9, 10) and the firmware run on an emulated Cortex-M4F.

Each reads forms and files; none is read by them.
"""
