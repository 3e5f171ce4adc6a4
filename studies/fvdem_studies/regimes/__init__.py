"""Where each gas model holds: the regime map of docs/studies/regimes.md (issue 18.8).

    python -m fvdem_studies.regimes            # Darcy rows measured, figure + CSV + table
    python -m fvdem_studies.regimes --table    # the table from the committed CSVs only

The seed's further work asks to "test the limit of these parameters, and finding out
which real world systems could be simulated". The map answers it for the three gas
models (Darcy; SIMPLE with the seed's inviscid gas; SIMPLE with the viscous gas) from
measurements the project keeps, each judged by one stated criterion
(:data:`fvdem_studies.regimes.classify.TOL`, 5 %):

* a lone grain (the dilute limit): the total gas force within 5 % of the isolated
  sphere's drag (Schiller & Naumann) at the undisturbed slip, against Re and the cell
  size (:mod:`fvdem_studies.regimes.data`, ``benchmarks/coupling_mesh.py``);
* a random bed (2-D porosity 0.73, 0.86): the permeability by seed eq. 5.3 within 5 % of
  the closure's own bed permeability at the bed's mean void fraction, against the cell
  size (:mod:`fvdem_studies.permeability.mesh`);
* Darcy: a lone grain's force against Stokes drag, and the force balance of sparse rows
  (the seed's eq. 4.1), against the rows' solid fraction (``benchmarks/darcy_dilute.py``);
* the uniform beds of the test suite (Ergun's pressure drop, the terminal velocity, the
  minimum fluidisation velocity), quoted with their tests (:data:`classify.SUITE`).

Grain size enters through Re = rho U d / mu and the cell size over d; the figure's top
axis gives the diameter of a 2700 kg/m^3 sphere whose terminal Re in air is that Re.
"""
