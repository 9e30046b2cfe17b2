"""Rigid-plastic analytical models of Sridhar, Fleck & Akisanya (2000), plain numpy/scipy.

Modules (import them directly; nothing is imported here so that the package stays light):

- :mod:`compaction.analytical.geometry` -- Sec. 2.2 geometry, Eqs. 2-4 and 7-14;
- :mod:`compaction.analytical.slipline` -- slip-line fields of Sec. 3.2 (Fig. 6) and the
  field building blocks (centred fans, the net on two circular arcs, Hencky relations);
- :mod:`compaction.analytical.yield_surfaces` -- Stage I slip-line yield surfaces from
  mechanisms A-F (Sec. 4.1, Figs. 7-8) and Stage II fields (Sec. 4.5, Fig. 12);
- :mod:`compaction.analytical.upper_bound` -- rigid-block upper bounds A-F (Sec. 4.2,
  Eqs. 16-17, Fig. 10);
- :mod:`compaction.analytical.random_array` -- random-array upper bound (Sec. 4.4,
  Eqs. 18-30);
- :mod:`compaction.analytical.gurson` -- Gurson's plane-strain yield function, Eq. 31;
- :mod:`compaction.analytical.hexagonal` -- the hexagonal array's curve of Fig. 5(b)
  (Sec. 3.3), rebuilt with the square array's constructions.

None of these modules imports dolfinx, petsc4py or mpi4py.  Stresses are in units of the
uniaxial yield stress sigma_Y unless an argument says otherwise; the shear yield stress of
the von Mises matrix is k = sigma_Y / sqrt(3).
"""
