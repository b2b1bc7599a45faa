"""A study's jobs on a process pool: one numba thread per worker, each job in a fresh
process (spawned, one task per child), results in the order they finish."""
from __future__ import annotations


def run_pool(fn, jobs, workers: int = 2, desc: str = "study", unit: str = "job",
             progress: bool = True) -> list:
    """``fn(job)`` for every job of ``jobs`` on ``workers`` processes, with a progress bar;
    ``fn`` must be importable (a module-level function).  Returns what each call returned,
    in the order they finish.  Callers check every job before calling this."""
    import multiprocessing as mp
    from tqdm import tqdm
    from .. import checks
    checks.whole("workers", workers, 1)
    out = []
    with mp.get_context("spawn").Pool(workers, maxtasksperchild=1) as pool, \
            tqdm(total=len(jobs), desc=desc, unit=unit, disable=not progress) as bar:
        for res in pool.imap_unordered(fn, list(jobs)):
            out.append(res)
            bar.update()
    return out
