"""The reference tables' own runs at a given radius and modulus

See :mod:`dclab_hyperlut.solver.tables.reference_runs`; usage::

    python validation/reference_runs.py --radius 7.82 --emodulus 1.0
    python validation/reference_runs.py --reference HE-3D-FEM-22 \\
        --radius 7.82 --emodulus 1.0 5.0
"""
from dclab_hyperlut.solver.tables.reference_runs import main

if __name__ == "__main__":
    main()
