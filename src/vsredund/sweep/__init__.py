"""`vsredund sweep`: many variants of a scenario (a grid × seeded random draws, paired), run on local worker
processes or a Dask cluster, their results in one Parquet table, summarised by `vsredund sweep-report`.

    spec.py      the TOML spec → validated plan (PlannedRun: run_id, cell, draw, parameters, scenario)
    sampling.py  the random draws (pose ball, uniform, choice), seeded per key
    engine.py    which implementation runs a scenario
    worker.py    a batch of runs → outcome records (errors recorded, never raised)
    backends.py  local processes, Dask
    results.py   part files as runs finish, resume, results.parquet
    execute.py   the whole sweep
    stats.py     Wilson interval, exact McNemar and sign tests
    report.py    the printed summary and the figure
"""
