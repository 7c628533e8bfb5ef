"""What cstab writes and reads: HDF5 files of every form (schemas/*.schema.json), the inspect
summary (schemas/inspect.schema.json), and atomic output files.

Each form family registers its own HDF5 and summary part here (cstab.forms.*.hdf5, *.summary);
these modules hold what every form shares and dispatch on the form's class.
"""
