"""Neural-network identification: an MLP ensemble learns the forces, a second regression gives the coefficients.

An ANN gives no coefficients itself (REFERENCE.md §6; the paper's remark that it needs a second
regressor). So:

1. an ensemble of ``n_members`` MLPs (PyTorch, float64; default one hidden layer of 32 tanh
   units) learns (v', r', delta) -> X', Y', N', F'_N, T' from the rudder and hull rows, one
   network per member and channel. Each member has its own seeded initialisation and validation
   split (stratified by test group); training is full batch (L-BFGS by default, Adam on request)
   with early stopping on each network's validation loss (its best weights are kept). Inputs and
   outputs are standardised; a linear skip connection carries the linear part, so the hidden
   layer learns the curvature.
2. The members' predictions on a dense grid *inside the tested range* (the convex hull of the
   hull tests' (beta, r'), the rudder tests' delta range at beta = r' = 0) replace the measured
   rows, and the least-squares sequence of :mod:`surrogate.stages` runs on them: once on the
   ensemble mean (``coefficients_``) and once per member (``samples_``). Open-water and
   resistance rows (a 1-D polynomial, a constant) are used as measured.

With ``model="abkowitz"`` the same two steps run on the one towed group at every speed: the
networks learn (v', r', delta, U/U0) -> X', Y', N' (the channels the Abkowitz regressions read;
the propeller turns at one rps), and the grid spans (beta, r', delta, U/U0) over the tested
speeds, kept within one grid step of a tested condition (:data:`GRIDS`), before the least
squares of :func:`surrogate.abkowitz.abkowitz_sequence` runs on it.

The networks are trained together, batched along one axis (their losses are independent; with
Adam each trains exactly as it would alone, with L-BFGS they share the line search). ``device``:
``"cpu"`` (default), ``"cuda"``, or ``"auto"`` (CUDA when available); the weights are drawn on the
CPU and the arithmetic is float64, so CPU and CUDA should give the same coefficients within float
tolerance (``tests/test_surrogate_ml.py`` checks it where a CUDA device exists). The ensemble spread measures how much the identified coefficients depend on the
network's initialisation and on which rows it trained on; it is not a calibrated sampling
covariance (least squares gives that).
"""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd

from surrogate.base import Identifier
from surrogate.errors import AbsentTestWarning
from surrogate.frame import CHANNELS, KINEMATICS, RowGroup
from surrogate.pipeline import run_regressions
from surrogate.solvers import LeastSquaresSolver

INPUTS = ("v", "r", "delta")
OUTPUTS = ("X_prime", "Y_prime", "N_prime", "F_N_prime", "T_prime")
"""The MMG identification's network inputs and outputs; in general the inputs are the kinematics
the learned groups carry (:data:`surrogate.frame.KINEMATICS`: with ``U`` for the Abkowitz model)
and the outputs the channels their regressions read."""
AS_MEASURED = ("open_water", "resistance")
"""Groups the second step takes as measured (a 1-D polynomial, a constant)."""
DEVICES = ("cpu", "cuda", "auto")
OPTIMIZERS = ("lbfgs", "adam")
GRIDS = {"mmg": (21, None), "abkowitz": (31, 1.0)}
"""Per model, the second step's default grid: points per varying axis, and how many grid steps a
point may lie from a tested condition (None: anywhere in their convex hull). The MMG plans fill
their (beta, r') hull; an Abkowitz plan along manoeuvres fills its 4-D (beta, r', delta, U) hull
thinly, and a fit over the whole hull spends the polynomial on states no test came near (with
the exact MMG forces of KVLCC2 L7 on the grid of its along-runs plan: turning indices 5.3-6.3 %
off over the whole hull, 1.1-1.3 % within one step of a 31-point grid)."""
CHECK_EVERY = 10
"""Adam: epochs between validation checks."""
LBFGS_ITERATIONS = 10
"""L-BFGS: iterations between validation checks (one 'epoch')."""


def resolve_device(device: str) -> str:
    import torch

    if device not in DEVICES:
        raise ValueError(f"device must be one of {DEVICES}, got {device!r}")
    if device == "auto":
        return "cuda" if torch.cuda.is_available() else "cpu"
    if device == "cuda" and not torch.cuda.is_available():
        raise RuntimeError("device='cuda' requested but torch finds no CUDA device (use device='cpu' or 'auto')")
    return device


def _validation_masks(group_of_row: np.ndarray, n_members: int, fraction: float, rng) -> np.ndarray:
    """(member, row) True where the row is held out for early stopping; stratified by group, >= 2 rows stay."""
    masks = np.zeros((n_members, group_of_row.size), dtype=bool)
    for m in range(n_members):
        for g in np.unique(group_of_row):
            rows = np.flatnonzero(group_of_row == g)
            n_val = min(int(round(fraction * rows.size)), max(rows.size - 2, 0))
            if n_val > 0:
                masks[m, rng.choice(rows, n_val, replace=False)] = True
    return masks


def train_ensemble(x, y, group_of_row, *, hidden=(32,), n_members=8, max_epochs=100, patience=10,
                   learning_rate=1e-2, final_lr_ratio=1e-2, weight_decay=0.0, validation_fraction=0.2, seed=1,
                   device="cpu", optimizer="lbfgs"):
    """Train the ensemble; returns a predictor ``f(x) -> (member, row, output)`` (numpy).

    One network per (member, output channel), all batched along one axis: each channel stops
    early on its own validation loss, so a noisy low-signal channel (T') does not stop the
    training of a clean one (Y'). A member's channels share its validation split.
    """
    import torch

    dev = torch.device(resolve_device(device))
    rng = np.random.default_rng(seed)
    n_out = y.shape[1]
    n_net = n_members * n_out
    val = _validation_masks(np.asarray(group_of_row), n_members, validation_fraction, rng)
    val = np.repeat(val, n_out, axis=0)  # network e = member e // n_out, channel e % n_out
    x_mean, x_std = x.mean(axis=0), x.std(axis=0)
    x_std[x_std == 0] = 1.0
    y_mean, y_std = y.mean(axis=0), y.std(axis=0)
    y_std[y_std == 0] = 1.0
    gen = torch.Generator().manual_seed(int(seed))
    sizes = (x.shape[1],) + tuple(int(h) for h in hidden) + (1,)
    params = []
    for n_in, n_next in zip(sizes[:-1], sizes[1:]):
        bound = np.sqrt(6.0 / (n_in + n_next))
        params.append((torch.rand((n_net, n_in, n_next), generator=gen, dtype=torch.float64) * 2 - 1) * bound)
        params.append(torch.zeros((n_net, 1, n_next), dtype=torch.float64))
    params.append((torch.rand((n_net, sizes[0], 1), generator=gen, dtype=torch.float64) * 2 - 1) * 0.1)
    params = [p.to(dev).requires_grad_(True) for p in params]

    def forward(ps, xs):
        h = xs.unsqueeze(0).expand(n_net, -1, -1)
        out = h
        for i in range(0, len(ps) - 3, 2):
            out = torch.tanh(out @ ps[i] + ps[i + 1])
        return (out @ ps[-3] + ps[-2] + h @ ps[-1])[..., 0]  # (network, row)

    X = torch.as_tensor((x - x_mean) / x_std, dtype=torch.float64, device=dev)
    Y = torch.as_tensor(((y - y_mean) / y_std).T, dtype=torch.float64, device=dev).repeat(n_members, 1)
    train_w = torch.as_tensor((~val).astype(float), device=dev)
    val_w = torch.as_tensor(val.astype(float), device=dev)
    n_train = train_w.sum(dim=1)
    n_val = val_w.sum(dim=1).clamp(min=1.0)
    has_val = torch.as_tensor(val.any(axis=1), device=dev)
    threads = torch.get_num_threads()
    if dev.type == "cpu":
        torch.set_num_threads(1)  # networks this small only lose time to thread synchronisation
    best = [p.detach().clone() for p in params]
    best_loss = torch.full((n_net,), float("inf"), dtype=torch.float64, device=dev)
    since = torch.zeros(n_net, dtype=torch.long, device=dev)
    stopped = torch.zeros(n_net, dtype=torch.long, device=dev)

    def losses():
        err = (forward(params, X) - Y) ** 2  # (network, row)
        return (err * train_w).sum(dim=1) / n_train, err

    def check(step):
        nonlocal best_loss, since, stopped
        with torch.no_grad():
            train_loss, err = losses()
            val_loss = torch.where(has_val, (err * val_w).sum(dim=1) / n_val, train_loss)
            better = val_loss < best_loss * (1.0 - 1e-9)
            for b, p in zip(best, params):
                b.copy_(torch.where(better.view(-1, *([1] * (p.dim() - 1))), p.detach(), b))
            best_loss = torch.where(better, val_loss, best_loss)
            stopped = torch.where(better, torch.full_like(stopped, step), stopped)
            since = torch.where(better, torch.zeros_like(since), since + 1)
            return bool((since > patience).all())

    if optimizer not in OPTIMIZERS:
        raise ValueError(f"optimizer must be one of {OPTIMIZERS}, got {optimizer!r}")
    epoch = -1
    try:
        if optimizer == "lbfgs":
            # full-batch L-BFGS on the sum of the independent losses (the networks share only the
            # line search); early stopping is checked after every ``LBFGS_ITERATIONS`` iterations
            opt = torch.optim.LBFGS(params, lr=1.0, max_iter=LBFGS_ITERATIONS, history_size=50,
                                    line_search_fn="strong_wolfe", tolerance_grad=0.0, tolerance_change=0.0)

            def closure():
                opt.zero_grad()
                loss = losses()[0].sum() + weight_decay * sum((p * p).sum() for p in params[:-1:2])
                loss.backward()
                return loss

            for epoch in range(int(max_epochs)):
                if check(epoch):
                    break
                opt.step(closure)
        else:
            opt = torch.optim.Adam(params, lr=learning_rate, weight_decay=weight_decay)
            sched = torch.optim.lr_scheduler.ExponentialLR(opt, gamma=final_lr_ratio ** (1.0 / max(int(max_epochs), 1)))
            for epoch in range(int(max_epochs)):
                if epoch % CHECK_EVERY == 0 and check(epoch // CHECK_EVERY):
                    break
                opt.zero_grad()
                losses()[0].sum().backward()
                opt.step()
                sched.step()
        check(int(max_epochs))
    finally:
        torch.set_num_threads(threads)

    def predict(xq: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            Xq = torch.as_tensor((xq - x_mean) / x_std, dtype=torch.float64, device=dev)
            out = forward(best, Xq).cpu().numpy()  # (network, row)
        out = out.reshape(n_members, n_out, -1).transpose(0, 2, 1)
        return out * y_std + y_mean

    predict.epochs = epoch + 1
    predict.best_epochs = stopped.cpu().numpy().reshape(n_members, n_out)
    return predict


def _conditions(group: RowGroup) -> np.ndarray:
    """(beta [rad], r', delta [rad][, U/U0]) of a group's rows: the axes a grid spans."""
    cols = [np.arcsin(-group.data["v"]), group.data["r"], group.data["delta"]]
    if "U" in group.data:
        cols.append(group.data["U"])
    return np.stack(cols, axis=1)


def _hull_grid(group: RowGroup, n: int, reach: float | None = None) -> np.ndarray:
    """(beta [rad], r', delta [rad][, U/U0]) on a grid over the tested region of a group's rows.

    ``n`` points per varying axis; kept: the points inside the convex hull of the tested
    conditions and, with ``reach``, within ``reach`` grid steps (on every axis) of a tested one,
    for plans that fill their hull thinly (conditions along manoeuvres).
    """
    from scipy.spatial import Delaunay

    pts = _conditions(group)
    dim = pts.shape[1]
    varying = np.flatnonzero(np.ptp(pts, axis=0) > 1e-12)
    axes = [np.linspace(pts[:, k].min(), pts[:, k].max(), n) if k in varying else np.array([pts[0, k]])
            for k in range(dim)]
    if varying.size == 0 or reach is None:
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, dim)
    else:
        # the grid nodes within ``reach`` steps of each tested condition, enumerated from the
        # conditions (not by testing all n^dim nodes); np.unique keeps the meshgrid's order
        frac = (pts[:, varying] - pts[:, varying].min(axis=0)) / (np.ptp(pts[:, varying], axis=0) / max(n - 1, 1))
        span = np.arange(-int(np.ceil(reach)), int(np.ceil(reach)) + 1)
        offsets = np.stack(np.meshgrid(*[span] * varying.size, indexing="ij"), axis=-1).reshape(-1, varying.size)
        nodes = np.floor(frac)[:, None, :] + offsets[None]
        near = np.all((nodes >= 0) & (nodes <= n - 1) & (np.abs(nodes - frac[:, None, :]) <= reach + 1e-9), axis=2)
        nodes = np.unique(nodes[near].astype(int), axis=0)
        grid = np.tile([a[0] for a in axes], (len(nodes), 1))
        for j, k in enumerate(varying):
            grid[:, k] = axes[k][nodes[:, j]]
    if varying.size == 0:
        return grid
    scale = np.ptp(pts[:, varying], axis=0)
    if varying.size >= 2:
        tri = Delaunay(pts[:, varying] / scale)
        inside = tri.find_simplex(grid[:, varying] / scale, tol=1e-9) >= 0
        grid = grid[inside]
    return grid


def synthetic_groups(groups: dict, predictions: np.ndarray, grids: dict, outputs=OUTPUTS) -> dict:
    """Row groups of network predictions on the grids (``predictions[..]`` over ``outputs``)."""
    out = {g: grp for g, grp in groups.items() if g in AS_MEASURED}
    start = 0
    for g, grid in grids.items():
        n = grid.shape[0]
        pred = predictions[start:start + n]
        start += n
        beta, r, delta = grid[:, 0], grid[:, 1], grid[:, 2]
        data = {"v": -np.sin(beta), "u": np.cos(beta), "r": r, "delta": delta}
        if grid.shape[1] > 3:
            data["U"] = grid[:, 3]
        data.update({c: pred[:, k] for k, c in enumerate(outputs)})
        out[g] = RowGroup(g, pd.RangeIndex(n), (f"ANN grid ({n} points)",), data)
    return out


class ANN(Identifier):
    """MMG coefficients from an MLP ensemble's force predictions by a second least-squares step.

    Parameters
    ----------
    hidden : tuple of int
        Hidden layer widths (tanh).
    n_members : int
        Ensemble size (``samples_`` has one row per member).
    optimizer : "lbfgs" or "adam"
        Full-batch L-BFGS (strong Wolfe line search; one "epoch" is 10 iterations) or Adam
        (one epoch is one step, validation checked every 10).
    max_epochs, patience : int
        Epochs at most; a network stops improving its kept weights after ``patience`` validation
        checks without a better validation loss, and training ends when all have.
    learning_rate, final_lr_ratio, weight_decay : float
        Adam's learning rate, decaying exponentially to ``final_lr_ratio`` times its start over
        ``max_epochs``; L2 weight decay (both optimizers).
    validation_fraction : float
        Rows held out per member (stratified by test group) for early stopping.
    grid_points : int or None
        Points per varying axis of the dense grid of the second regression (None: :data:`GRIDS`,
        21 for MMG, 31 for Abkowitz, whose grid keeps only points within one step of a tested
        condition).
    seed : int
        Seeds the initialisation (torch) and the validation splits (numpy).
    device : "cpu", "cuda" or "auto"

    The other parameters are those of :class:`~surrogate.LeastSquares`.
    """

    method = "ann"

    parameters = {"hidden": (32,), "n_members": 8, "optimizer": "lbfgs", "max_epochs": 100, "patience": 10,
                  "learning_rate": 1e-2, "final_lr_ratio": 1e-2, "weight_decay": 0.0, "validation_fraction": 0.2,
                  "grid_points": None, "seed": 1, "device": "cpu"}

    def _identify(self, groups, sequence, prior):
        regs = list(sequence.regressions)
        learned = [g for g in groups if g not in AS_MEASURED]
        solver = LeastSquaresSolver()

        def second_step(g):
            return run_regressions(g, regs, solver, prior.constants, prior.values, self.absent_tests)

        if not learned:
            fit = second_step(groups)
            names = sequence.identified_names(fit.fitted_names)
            return {"fit": fit, "covariance": pd.DataFrame(np.nan, index=names, columns=names),
                    "dof": pd.Series(np.inf, index=names), "samples": None,
                    "notes": ["ANN: no rudder or hull tests to learn; open water and resistance by least squares"]}
        inputs = [k for k in KINEMATICS if all(k in groups[g].data for g in learned)]
        outputs = [c for c in CHANNELS if any(c in r.channels for r in regs if r.group in learned)]
        x = np.concatenate([np.stack([groups[g].data[k] for k in inputs], axis=1) for g in learned])
        y = np.concatenate([np.stack([groups[g].data[c] for c in outputs], axis=1) for g in learned])
        which = np.concatenate([np.full(groups[g].n_rows, i) for i, g in enumerate(learned)])
        predict = train_ensemble(
            x, y, which, hidden=self.hidden, n_members=int(self.n_members), max_epochs=self.max_epochs,
            patience=self.patience, learning_rate=self.learning_rate, final_lr_ratio=self.final_lr_ratio,
            weight_decay=self.weight_decay,
            validation_fraction=self.validation_fraction, seed=self.seed, device=self.device,
            optimizer=self.optimizer)
        default_points, reach = GRIDS[sequence.model]
        n = default_points if self.grid_points is None else int(self.grid_points)
        grids = {}
        for g in learned:
            if g == "rudder":
                d = groups[g].data["delta"]
                delta = np.linspace(d.min(), d.max(), 2 * n)
                grids[g] = np.stack([np.zeros_like(delta), np.zeros_like(delta), delta], axis=1)
            else:
                grids[g] = _hull_grid(groups[g], n, reach)
        grid_all = np.concatenate(list(grids.values()))
        query = np.concatenate([-np.sin(grid_all[:, :1]), grid_all[:, 1:]], axis=1)  # (v', r', delta[, U]) = inputs
        member_pred = predict(query)  # (member, point, output)
        fit = second_step(synthetic_groups(groups, member_pred.mean(axis=0), grids, outputs))
        names = sequence.identified_names(fit.fitted_names)
        rows = []
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", AbsentTestWarning)  # the ensemble-mean fit above has warned
            for m in range(member_pred.shape[0]):
                member = synthetic_groups(groups, member_pred[m], grids, outputs)
                values = sequence.final_values(second_step(member).known)
                rows.append([values[k] for k in names])
        samples = pd.DataFrame(rows, columns=names).rename_axis("sample")
        kept = predict.best_epochs
        notes = [f"ANN: {self.n_members} members x {len(outputs)} channels, MLP {tuple(self.hidden)} (tanh, linear "
                 f"skip), {self.optimizer}; best validation weights at epochs {int(kept.min())}-{int(kept.max())} "
                 f"(median {int(np.median(kept))}) of {predict.epochs} run; device {resolve_device(self.device)}; "
                 f"second step: least squares on {sum(g.shape[0] for g in grids.values())} grid points inside the "
                 "tested range",
                 "ANN uncertainty: spread of the ensemble members (initialisation and validation split), "
                 "not a calibrated sampling covariance"]
        return {"fit": fit, "covariance": samples.cov(), "dof": pd.Series(np.inf, index=names),
                "samples": samples, "notes": notes}
