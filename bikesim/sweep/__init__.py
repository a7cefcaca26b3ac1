"""Parameter sweeps: thousands to millions of bicycles (``bikesim sweep``;
extra: ``pip install 'bikesim[sweep]'`` for Dask, Parquet and the maps).

``spec`` reads a sweep file, ``linear`` and ``ride`` are the two tasks
(one bicycle each), ``runner`` spreads the bicycles over this process,
local worker processes or a Dask cluster and writes the results in order,
``plot`` draws the map over two varied parameters.
"""
