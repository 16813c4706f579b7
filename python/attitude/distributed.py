"""Run a filter over many logs on a Dask ``distributed`` cluster: one task per log.

``map_logs(client, paths, filter="default", **options)`` works with any
``dask.distributed.Client`` — a ``LocalCluster`` on one machine, ``dask_jobqueue.SLURMCluster``
on an HPC system, ``dask_kubernetes`` on Kubernetes — unchanged; the workers need this package
installed (the same version). Each task runs its log with :func:`attitude.run_log` on the
worker (so only the path travels, not the data), the CLI's own pipeline (``attitude run``
bit for bit), and returns one small row. Dask is an optional dependency
(``pip install ./python[dask]``); ``import attitude`` works without it, and this module imports
Dask only inside :func:`map_logs`.
"""

import os

import attitude

__all__ = ["map_logs", "run_log", "FILTERS"]

#: The ``filter`` names, as the CLI's ``--filter``: ``default`` is the robust filter.
FILTERS = ("default", "robust", "mahony", "madgwick")

def log_files(folder):
    """The ``*.csv`` / ``*.csv.gz`` files of a folder, sorted (as ``attitude run FOLDER``)."""
    names = sorted(os.listdir(folder))
    return [
        os.path.join(folder, n)
        for n in names
        if (n.endswith(".csv") or n.endswith(".csv.gz")) and os.path.isfile(os.path.join(folder, n))
    ]


def trial_name(path):
    """The log's name: its file name without ``.csv`` / ``.csv.gz`` (as ``attitude eval``)."""
    n = os.path.basename(str(path))
    for ext in (".csv.gz", ".csv"):
        if n.endswith(ext):
            return n[: -len(ext)]
    return n


def run_log(path, filter="default", offline=False, no_mag=False, mode=None, read_options=None, **params):
    """Runs one log (what one task of :func:`map_logs` does) and returns its row (a dict).

    path: a log :func:`attitude.run_log` reads (CSV or flight log). filter: one of
    :data:`FILTERS`. offline: the robust filter's offline smoother (``attitude run --offline``;
    filter must be default or robust). no_mag: ignore the magnetometer (6D, ``--no-mag``).
    mode: BROAD's metric mode, "9d" or "6d" (default "6d" with ``no_mag``, else "9d").
    read_options: a dict of :func:`attitude.read_log` column options. params: the keywords of
    :func:`attitude.run_log` (the filter's parameters, ``vel_sigma_m_s``, ``calibration``, ...).
    The estimate is :func:`attitude.run_log`'s, the CLI's pipeline, bit for bit.

    Row: ``name``, ``path``, ``samples`` (input rows = output rows), ``status_<flag>`` for every
    status flag (samples carrying it; flag names as in the CLI's status column), and when the
    log has a ground truth (``q_*`` columns): ``evaluated``, ``total_rmse_deg``,
    ``heading_rmse_deg``, ``inclination_rmse_deg`` (BROAD's metric with the log's movement mask,
    as ``attitude eval``), else those are None.
    """
    if filter not in FILTERS:
        raise ValueError(f"filter must be one of {', '.join(FILTERS)}, got {filter!r}")
    if mode is None:
        mode = "6d" if no_mag else "9d"
    if no_mag:
        params = {**params, "use_mag": False}
    est = attitude.run_log(path, filter, offline=offline, **(read_options or {}), **params)
    status = est["status"]
    row = {"name": trial_name(path), "path": str(path), "samples": int(len(status))}
    for name, count in attitude.Status.counts(status).items():
        row[f"status_{name}"] = count
    err = {"evaluated": None, "total_rmse_deg": None, "heading_rmse_deg": None, "inclination_rmse_deg": None}
    d = attitude.read_log(path, **(read_options or {}))
    if "quat" in d:
        e = attitude.broad_errors(est["quat"], d["quat"], d.get("movement"), mode=mode)
        err = {k: e[k] for k in err}
    row.update(err)
    return row


def map_logs(client, paths, filter="default", **options):
    """Runs ``filter`` over every log on a Dask cluster, one task per log; one row per log.

    client: any ``dask.distributed.Client``. paths: a list of log paths, or a folder (its
    ``*.csv`` / ``*.csv.gz`` files, sorted). filter: "default" (the robust filter), "robust",
    "mahony" or "madgwick". options: those of :func:`run_log` (``offline``, ``no_mag``, ``mode``,
    ``read_options``) and the filter's keyword parameters, the same for every log.

    Returns the rows of :func:`run_log` in the order of ``paths`` (a list of dicts; e.g.
    ``pandas.DataFrame(rows)``). The paths must be readable by the workers (a shared file
    system on a cluster). A log that fails raises its error here (Dask re-raises it).
    """
    if isinstance(paths, (str, os.PathLike)) and os.path.isdir(paths):
        paths = log_files(paths)
    paths = [str(p) for p in paths]
    if filter not in FILTERS:
        raise ValueError(f"filter must be one of {', '.join(FILTERS)}, got {filter!r}")
    futures = client.map(run_log, paths, filter=filter, pure=False, **options)
    return client.gather(futures)

