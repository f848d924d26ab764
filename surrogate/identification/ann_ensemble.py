"""The ANN identifier's ensemble: MLPs from the row conditions to the measured channels, trained together.

One network per (member, output channel), all batched along one axis (their losses are
independent; with Adam each trains exactly as it would alone, with L-BFGS they share the line
search), float64, one hidden layer of tanh units by default and a linear skip connection that
carries the linear part. Each member has its own seeded initialisation and validation split
(stratified by test group); training is full batch with early stopping on each network's
validation loss (its best weights are kept).
"""

from __future__ import annotations

import functools

import numpy as np

DEVICES = ("cpu", "cuda", "auto")
OPTIMIZERS = ("lbfgs", "adam")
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


@functools.cache
def _eager_lbfgs():
    """torch.optim.LBFGS with its ``add_param_group`` and ``zero_grad`` called as plain functions.

    torch.optim wraps both in ``torch._disable_dynamo``, which only keeps torch.compile from tracing into them, and
    whose first call imports ``torch._dynamo`` to do so (sympy, the inductor's configuration: about 2 s of CPU, the
    most of the ANN's fit after the training itself). Nothing here is compiled, so the functions the wrappers hold
    (``functools.wraps``' ``__wrapped__``) do exactly the same, and L-BFGS's own ``step`` (under ``torch.no_grad``)
    never imports it. Where a torch version wraps them otherwise (no ``__wrapped__``), its own methods stay."""
    import torch

    def plain(method):
        return getattr(method, "__wrapped__", method)

    return type("EagerLBFGS", (torch.optim.LBFGS,), {
        "add_param_group": plain(torch.optim.Optimizer.add_param_group),
        "zero_grad": plain(torch.optim.Optimizer.zero_grad)})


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
    nets = _Ensemble(x, y, group_of_row, hidden, n_members, validation_fraction, seed, dev)
    threads = torch.get_num_threads()
    if dev.type == "cpu":
        torch.set_num_threads(1)  # networks this small only lose time to thread synchronisation
    nets.start_early_stopping()
    if optimizer not in OPTIMIZERS:
        raise ValueError(f"optimizer must be one of {OPTIMIZERS}, got {optimizer!r}")
    try:
        if optimizer == "lbfgs":
            epoch = _train_lbfgs(nets, max_epochs, patience, weight_decay)
        else:
            epoch = _train_adam(nets, max_epochs, patience, learning_rate, final_lr_ratio, weight_decay)
        nets.check(int(max_epochs), patience)
    finally:
        torch.set_num_threads(threads)
    return nets.predictor(epoch)


def _train_lbfgs(nets: "_Ensemble", max_epochs, patience, weight_decay) -> int:
    """Full-batch L-BFGS on the sum of the independent losses (the networks share only the line search);
    early stopping is checked after every ``LBFGS_ITERATIONS`` iterations. Returns the last epoch run."""
    params = nets.params
    opt = _eager_lbfgs()(params, lr=1.0, max_iter=LBFGS_ITERATIONS, history_size=50,
                         line_search_fn="strong_wolfe", tolerance_grad=0.0, tolerance_change=0.0)

    def closure():
        opt.zero_grad()
        loss = nets.losses()[0].sum() + weight_decay * sum((p * p).sum() for p in params[:-1:2])
        loss.backward()
        return loss

    epoch = -1
    for epoch in range(int(max_epochs)):
        if nets.check(epoch, patience):
            break
        opt.step(closure)
    return epoch


def _train_adam(nets: "_Ensemble", max_epochs, patience, learning_rate, final_lr_ratio, weight_decay) -> int:
    """Adam, one full-batch step per epoch, the learning rate decaying exponentially to ``final_lr_ratio`` times
    its start; early stopping checked every ``CHECK_EVERY`` epochs. Returns the last epoch run."""
    import torch

    opt = torch.optim.Adam(nets.params, lr=learning_rate, weight_decay=weight_decay)
    sched = torch.optim.lr_scheduler.ExponentialLR(opt, gamma=final_lr_ratio ** (1.0 / max(int(max_epochs), 1)))
    epoch = -1
    for epoch in range(int(max_epochs)):
        if epoch % CHECK_EVERY == 0 and nets.check(epoch // CHECK_EVERY, patience):
            break
        opt.zero_grad()
        nets.losses()[0].sum().backward()
        opt.step()
        sched.step()
    return epoch


class _Ensemble:
    """The networks' weights, their standardised training data and validation weights, and the early stopping
    state (the best weights so far, their validation loss, the checks since, the check that kept them)."""

    def __init__(self, x, y, group_of_row, hidden, n_members, validation_fraction, seed, dev):
        import torch

        rng = np.random.default_rng(seed)
        self.n_members, self.n_out, self.dev = n_members, y.shape[1], dev
        self.n_net = n_net = n_members * self.n_out
        val = _validation_masks(np.asarray(group_of_row), n_members, validation_fraction, rng)
        val = np.repeat(val, self.n_out, axis=0)  # network e = member e // n_out, channel e % n_out
        self.x_mean, self.x_std = x.mean(axis=0), x.std(axis=0)
        self.x_std[self.x_std == 0] = 1.0
        self.y_mean, self.y_std = y.mean(axis=0), y.std(axis=0)
        self.y_std[self.y_std == 0] = 1.0
        gen = torch.Generator().manual_seed(int(seed))
        sizes = (x.shape[1],) + tuple(int(h) for h in hidden) + (1,)
        params = []
        for n_in, n_next in zip(sizes[:-1], sizes[1:]):
            bound = np.sqrt(6.0 / (n_in + n_next))
            params.append((torch.rand((n_net, n_in, n_next), generator=gen, dtype=torch.float64) * 2 - 1) * bound)
            params.append(torch.zeros((n_net, 1, n_next), dtype=torch.float64))
        params.append((torch.rand((n_net, sizes[0], 1), generator=gen, dtype=torch.float64) * 2 - 1) * 0.1)
        self.params = [p.to(dev).requires_grad_(True) for p in params]
        self.X = torch.as_tensor((x - self.x_mean) / self.x_std, dtype=torch.float64, device=dev)
        self.Y = torch.as_tensor(((y - self.y_mean) / self.y_std).T, dtype=torch.float64,
                                 device=dev).repeat(n_members, 1)
        self.train_w = torch.as_tensor((~val).astype(float), device=dev)
        self.val_w = torch.as_tensor(val.astype(float), device=dev)
        self.n_train = self.train_w.sum(dim=1)
        self.n_val = self.val_w.sum(dim=1).clamp(min=1.0)
        self.has_val = torch.as_tensor(val.any(axis=1), device=dev)

    def start_early_stopping(self) -> None:
        import torch

        n_net, dev = self.n_net, self.dev
        self.best = [p.detach().clone() for p in self.params]
        self.best_loss = torch.full((n_net,), float("inf"), dtype=torch.float64, device=dev)
        self.since = torch.zeros(n_net, dtype=torch.long, device=dev)
        self.stopped = torch.zeros(n_net, dtype=torch.long, device=dev)

    def forward(self, ps, xs):
        import torch

        h = xs.unsqueeze(0).expand(self.n_net, -1, -1)
        out = h
        for i in range(0, len(ps) - 3, 2):
            out = torch.tanh(out @ ps[i] + ps[i + 1])
        return (out @ ps[-3] + ps[-2] + h @ ps[-1])[..., 0]  # (network, row)

    def losses(self):
        err = (self.forward(self.params, self.X) - self.Y) ** 2  # (network, row)
        return (err * self.train_w).sum(dim=1) / self.n_train, err

    def check(self, step: int, patience: int) -> bool:
        """Keep each network's weights where its validation loss improved; True when none has for ``patience``
        checks."""
        import torch

        with torch.no_grad():
            train_loss, err = self.losses()
            val_loss = torch.where(self.has_val, (err * self.val_w).sum(dim=1) / self.n_val, train_loss)
            better = val_loss < self.best_loss * (1.0 - 1e-9)
            for b, p in zip(self.best, self.params):
                b.copy_(torch.where(better.view(-1, *([1] * (p.dim() - 1))), p.detach(), b))
            self.best_loss = torch.where(better, val_loss, self.best_loss)
            self.stopped = torch.where(better, torch.full_like(self.stopped, step), self.stopped)
            self.since = torch.where(better, torch.zeros_like(self.since), self.since + 1)
            return bool((self.since > patience).all())

    def predictor(self, epoch: int):
        """``f(x) -> (member, row, output)`` from the kept weights, with ``epochs`` run and ``best_epochs`` kept."""
        import torch

        def predict(xq: np.ndarray) -> np.ndarray:
            with torch.no_grad():
                Xq = torch.as_tensor((xq - self.x_mean) / self.x_std, dtype=torch.float64, device=self.dev)
                out = self.forward(self.best, Xq).cpu().numpy()  # (network, row)
            out = out.reshape(self.n_members, self.n_out, -1).transpose(0, 2, 1)
            return out * self.y_std + self.y_mean

        predict.epochs = epoch + 1
        predict.best_epochs = self.stopped.cpu().numpy().reshape(self.n_members, self.n_out)
        return predict
