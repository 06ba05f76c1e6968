"""Monte-Carlo certificates: how likely is a plan to go slack on a real robot?

A real robot's payload mass, centre of mass, cable lengths, stiffness and
winch tracking are known only within some error (:class:`Uncertainty`, the
``uncertainty:`` block of a problem file).  :func:`certify` plays one CSV on
N elastic simulations (:mod:`planner.simulate`), each with errors drawn from
that set, and reports the runs in which a cable went slack, a 95 % upper
bound on the slack probability (Clopper-Pearson), quantiles of the smallest
tension, of the tracking error and of the tilt, and the worst run's draw, so
that it can be replayed with ``planner simulate``.

The draws: run r uses ``numpy.random.default_rng([seed, r])``, so every run's
errors depend only on the seed and its index: the same seed gives the same
draws, and the same certificate, on any number of workers.  Within the set:

- mass m (1 + U(-a, a)), the inertia scaled with it;
- a CoM offset uniform in the ball of radius r around P;
- each cable's length error U(-e, e) (a mismatch inside a pair included);
- each cable's EA (1 + U(-s, s));
- each winch (all three alike) following its command through a first-order
  lag U(0, T).

The runs go out in batches (vectorised in :func:`planner.simulate.simulate_cases`)
to a Dask cluster: a local one of the machine's cores by default, or an
existing one by the address of its scheduler (``tcp://host:8786``).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, Optional

import numpy as np

from ..cluster import dask_client
from ..plots.common import finish, new_figure
from ..simulate import Case, simulate_cases
from .rows import RowError
from ..robot.uncertainty import Uncertainty

if TYPE_CHECKING:
    from ..robot.robot import Robot
    from ..plots.common import PlotOutput
    from ..plots.common import PlotPath

#: Runs simulated together in one task (one vectorised batch).
BATCH = 8


def _case(robot, draw: dict) -> Case:
    return Case.of(robot, com_offset=draw["com_offset"], stiffness=draw["stiffness"],
                   length_error=draw["length_error"], lag=draw["lag"] or None,
                   mass=draw["mass"], damping=draw.get("damping"))


def simulate_draws(robot: Robot, rows, draws) -> list:
    """Simulate one batch of draws (a Dask task): per run its ``run``,
    ``slack`` (a cable without tension at some step), ``min_tension`` (N),
    ``max_tracking_error`` (m), ``max_tilt_deg`` and ``note``.

    A draw that cannot even start (no static equilibrium holds the platform
    at rest, or a cable's unstretched length reaches zero) counts as slack,
    with tension 0 and the simulator's reason as its note; rows that the
    simulation refuses (:class:`planner.simulate.rows.RowError`) raise.
    """
    try:
        results = simulate_cases(robot, rows, [_case(robot, d) for d in draws])
    except RowError:
        raise                               # the CSV is bad, not the draw
    except ValueError as exc:
        if len(draws) == 1:
            return [{"run": draws[0]["run"], "slack": True, "min_tension": 0.0,
                     "max_tracking_error": math.nan, "max_tilt_deg": math.nan,
                     "note": str(exc)}]
        return [s for d in draws for s in simulate_draws(robot, rows, [d])]
    return [{"run": d["run"], "slack": bool(r.slack), "min_tension": float(r.min_tension.min()),
             "max_tracking_error": r.max_error, "max_tilt_deg": math.degrees(r.max_tilt),
             "note": ""} for d, r in zip(draws, results)]


def slack_upper_bound(slack_runs: int, runs: int, confidence: float = 0.95) -> float:
    """One-sided Clopper-Pearson upper bound on a probability observed as
    ``slack_runs`` of ``runs``."""
    if slack_runs >= runs:
        return 1.0
    from scipy.stats import beta
    return float(beta.ppf(confidence, slack_runs + 1, runs - slack_runs))


def _quantiles(x, high: bool) -> dict:
    """p50 and p99 / max (``high``) or p50, p01 / min of the finite values
    (NaN: runs that never started); None for none."""
    x = np.asarray(x, dtype=float)
    x = x[np.isfinite(x)]
    if not x.size:
        return {"p50": None, "p99": None, "max": None} if high else \
            {"p50": None, "p01": None, "min": None}
    if high:
        return {"p50": float(np.quantile(x, 0.5)), "p99": float(np.quantile(x, 0.99)),
                "max": float(x.max())}
    return {"p50": float(np.quantile(x, 0.5)), "p01": float(np.quantile(x, 0.01)),
            "min": float(x.min())}


@dataclass
class Certificate:
    """What :func:`certify` found; :meth:`to_dict` is the sidecar's
    ``certificate`` block and ``planner certify --json``."""

    runs: int
    slack_runs: int
    slack_probability_upper95: float
    seed: int
    min_tension: dict
    max_tracking_error: dict
    max_tilt_deg: dict
    worst: dict
    uncertainty: dict
    samples: list

    def passed(self, max_slack_probability: float = 0.01) -> bool:
        """No run went slack and the 95 % upper bound is below the given
        probability."""
        return self.slack_runs == 0 and self.slack_probability_upper95 < max_slack_probability

    def to_dict(self) -> dict:
        out = asdict(self)
        out.pop("samples")
        return out


def certify(robot: Robot, rows: dict, uncertainty: Uncertainty, runs: int, seed: int = 0,
            scheduler: Optional[str] = None, workers: Optional[int] = None,
            progress: bool = False, connect_timeout: Optional[float] = None) -> Certificate:
    """Play CSV columns on ``runs`` elastic simulations with drawn errors, on Dask.

    Parameters
    ----------
    robot : Robot
        The robot the CSV was planned for (the nominal one).
    rows : dict of str -> ndarray, shape (N,)
        The CSV's columns (:func:`planner.read_csv`).
    uncertainty : Uncertainty
    runs : int
        Number of simulations, >= 1.
    seed : int
        Seed of the draws (module docstring).
    scheduler : str, optional
        Address of an existing Dask scheduler; default a local cluster.
    workers : int, optional
        Workers of the local cluster (default: the machine's cores).
    progress : bool
        A progress bar on the terminal.
    connect_timeout : float, optional
        Seconds to wait for the scheduler at ``scheduler``, the connection
        and Dask's handshake (default
        :data:`planner.cluster.CONNECT_TIMEOUT`).

    Returns
    -------
    Certificate

    Raises
    ------
    InputError
        When the cluster cannot be had (:func:`planner.cluster.dask_client`).
    """
    if int(runs) < 1:
        raise ValueError(f"runs must be >= 1, got {runs}")
    draws = [uncertainty.draw(robot, r, seed) for r in range(int(runs))]
    batches = [draws[k:k + BATCH] for k in range(0, len(draws), BATCH)]
    with dask_client(scheduler, workers, connect_timeout) as client:
        shared = client.scatter([robot, rows], broadcast=True)
        futures = [client.submit(simulate_draws, shared[0], shared[1], b, pure=False)
                   for b in batches]
        samples = _gather(futures, len(draws), progress)
    samples.sort(key=lambda s: s["run"])
    slack = sum(s["slack"] for s in samples)
    worst = min(samples, key=lambda s: (not s["slack"], s["min_tension"]))
    return Certificate(
        runs=len(samples), slack_runs=int(slack),
        slack_probability_upper95=slack_upper_bound(slack, len(samples)), seed=int(seed),
        min_tension=_quantiles([s["min_tension"] for s in samples], high=False),
        max_tracking_error=_quantiles([s["max_tracking_error"] for s in samples], high=True),
        max_tilt_deg=_quantiles([s["max_tilt_deg"] for s in samples], high=True),
        worst=dict(draws[worst["run"]], **{k: worst[k] for k in worst if k != "run"}),
        uncertainty=asdict(uncertainty), samples=samples)


def _gather(futures, total: int, progress: bool) -> list:
    """The samples of every batch's future, as they complete (a progress bar
    of ``total`` runs on the terminal with ``progress``)."""
    # Imported once dask_client has refused a malformed Dask configuration.
    from dask.distributed import as_completed
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=total, desc="certify", unit="run", leave=False)
    samples = []
    for future in as_completed(futures):
        part = future.result()
        samples.extend(part)
        if bar is not None:
            bar.update(len(part))
    if bar is not None:
        bar.close()
    return samples


def plot_certificate(cert: Certificate, path: Optional[PlotPath] = None,
                     title: Optional[str] = None) -> PlotOutput:
    """Histograms of the smallest tension, the tracking error
    and the tilt over the runs.

    Parameters
    ----------
    cert : Certificate
    path : str, os.PathLike, binary file or None
        Where to write the picture (:func:`planner.plots.finish`); None
        returns the Figure.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure, pathlib.Path or file
        The Figure without ``path``, else the file written.
    """
    fig = new_figure((11.0, 3.6))
    axes = fig.subplots(1, 3)
    series = (("min_tension", "smallest tension (N)", 1.0),
              ("max_tracking_error", "largest tracking error (mm)", 1e3),
              ("max_tilt_deg", "largest tilt (deg)", 1.0))
    for ax, (key, label, scale) in zip(axes, series):
        ax.hist([scale * s[key] for s in cert.samples], bins=min(40, max(5, cert.runs // 5)),
                color="#0072b2")
        ax.set_xlabel(label)
        ax.grid(True, color="0.9", lw=0.6)
    axes[0].axvline(0.0, color="#d55e00", lw=1.0)
    axes[0].set_ylabel("runs")
    fig.suptitle(title or (f"{cert.runs} runs, {cert.slack_runs} slack; slack probability "
                           f"<= {cert.slack_probability_upper95:.3g} (95 %), seed {cert.seed}"),
                 fontsize=10, x=0.01, ha="left")
    fig.tight_layout(rect=(0, 0, 1, 0.92))
    return finish(fig, path)
