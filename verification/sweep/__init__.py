"""Dispersion and design-space sweeps of the MASV model on Dask.

    spec      the sweep TOML: parameters by name, their distributions or grids, validated
    sampling  Latin hypercube / Sobol samples (scipy.stats.qmc), seeded; grids crossed
    variant   the shared structural data (modal data once per structural variant) and how a
              sample's parameters modify it (load-stiffness scale derived in its docstring)
    engine    the execution on a distributed.Client (LocalCluster by default), progress, table
    worst     the K worst samples rebuilt in Exudyn and checked by the suite's V6-V9
    report    Parquet + CSV table with units, HTML section (figures embedded), octave verdict
    command   ``masv sweep``
"""
