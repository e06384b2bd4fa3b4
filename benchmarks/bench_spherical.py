"""Speed of our S² → SO(3) → SO(3) layers against e3nn's primitives and a dense implementation.

One training step (forward, backward, Adam step) of ``S2Conv(1, c, 16, 8)`` → ReLU →
``SO3Conv(c, c, 8, 4)`` on a batch of 32 images of 32 × 32, at channel widths c = 3 and 13, for

- **ours**, :mod:`thesislib.spherical.layers` (half spectra of real signals, real Wigner-d tables
  in batched real products; at these sizes the S² analysis is an FFT, the SO(3) analysis and the
  azimuthal syntheses single real matrix products);
- **e3nn** 0.6.0, the maintained peer: the same network on its ``FromS2Grid``, ``o3.Linear`` and
  ``SO3Grid`` (``benchmarks/e3nn_network.py``; same grids, kernel points and parameter count);
- **dense**, :mod:`thesislib.spherical.dense` (the same padded spectra with complex tables and
  every azimuthal sum a complex matrix product: the straightforward version of ours).

The three are stepped in turns (the order rotates from round to round), after ``warm_up`` steps
each, so a slow moment of the shared machine falls on all of them alike, and the whole measurement
is repeated ``rounds`` times: the
ratios are given for each round, so their spread is visible. Target: ours at least 1.2 times
faster than e3nn at c = 13. e3nn is a benchmark-only extra (``make bench`` installs
``benchmarks/requirements.txt``); without it the e3nn column is left out.

**The allocator.** With glibc's default settings, a freed block of more than its (dynamic) mmap
threshold goes back to the operating system and the next step faults its pages in again, and the
threshold a process ends up with depends on its history: from one process to the next, our step
took 23 or 29 ms, e3nn's 28-31 ms. So the script first asks glibc (``mallopt``) to keep blocks of
up to 128 MB in its heap, for all three arms alike: what is measured is then arithmetic and memory
traffic, not page faults. ``--default-allocator`` measures without it.
Run alone: ``.venv/bin/python benchmarks/bench_spherical.py [repeats] [rounds] [--default-allocator]``.
"""

import ctypes
import sys
import time

import numpy as np
import torch

from thesislib.spherical.dense import DenseS2Conv, DenseSO3Conv
from thesislib.spherical.layers import S2Conv, SO3Conv

try:
    from e3nn_network import E3nnS2Conv, E3nnSO3Conv, check_same_sizes
except ImportError as error:  # e3nn is not installed: pip install -r benchmarks/requirements.txt
    print(f"e3nn is not available ({error}); its column is left out")
    E3nnS2Conv = None

TARGET_RATIO = 1.2
WARM_UP = 10


def steady_allocator() -> bool:
    """glibc: serve blocks of up to 128 MB from the heap and keep up to 256 MB of freed memory
    (``M_MMAP_THRESHOLD`` = -3, ``M_TRIM_THRESHOLD`` = -1), so no step faults its temporaries in
    again. False where there is no glibc."""
    try:
        libc = ctypes.CDLL("libc.so.6")
    except OSError:
        return False
    return bool(libc.mallopt(-3, 128 << 20)) and bool(libc.mallopt(-1, 256 << 20))


def network(s2, so3, c):
    torch.manual_seed(0)
    return torch.nn.ModuleList([s2(1, c, 16, 8), so3(c, c, 8, 4)])


def stepper(net, x):
    optimiser = torch.optim.Adam(net.parameters(), lr=1e-3)

    def step():
        loss = net[1](torch.relu(net[0](x))).pow(2).mean()
        optimiser.zero_grad(set_to_none=True)
        loss.backward()
        optimiser.step()

    return step


def main(repeats: int = 20, rounds: int = 3, default_allocator: bool = False) -> None:
    allocator = "glibc's defaults" if default_allocator else \
        ("glibc keeps blocks up to 128 MB" if steady_allocator() else "the default allocator (no glibc)")
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads; one step = forward + backward + Adam, batch 32; "
          f"{WARM_UP} warm-up steps each, then {repeats} steps in turns, {rounds} rounds; {allocator}")
    x = torch.randn(32, 1, 32, 32)
    met = None
    for c in (3, 13):
        nets = {"ours": network(S2Conv, SO3Conv, c), "dense": network(DenseS2Conv, DenseSO3Conv, c)}
        if E3nnS2Conv is not None:
            nets["e3nn"] = network(E3nnS2Conv, E3nnSO3Conv, c)
            check_same_sizes(nets["ours"], nets["e3nn"], x)
        steps = {name: stepper(net, x) for name, net in nets.items()}
        ratios = {name: [] for name in steps if name != "ours"}
        for round_ in range(rounds):
            times = {name: [] for name in steps}
            for step in steps.values():
                for _ in range(WARM_UP if round_ == 0 else 2):
                    step()
            order = list(steps)[round_ % len(steps):] + list(steps)[:round_ % len(steps)]
            for _ in range(repeats):
                for name in order:
                    step = steps[name]
                    start = time.perf_counter()
                    step()
                    times[name].append(time.perf_counter() - start)
            median = {name: float(np.median(t)) * 1000 for name, t in times.items()}
            for name in ratios:
                ratios[name].append(median[name] / median["ours"])
            print(f"c = {c:2d}, round {round_ + 1}: " + ", ".join(f"{name} {ms:6.1f} ms" for name, ms in median.items())
                  + "; " + ", ".join(f"{name} / ours = {r[-1]:.2f}" for name, r in ratios.items()))
        if c == 13 and "e3nn" in ratios:
            met = min(ratios["e3nn"]) >= TARGET_RATIO
            print(f"c = 13: e3nn / ours from {min(ratios['e3nn']):.2f} to {max(ratios['e3nn']):.2f} over {rounds} rounds")
    if met is not None:
        print(f"target: e3nn / ours >= {TARGET_RATIO} at c = 13 in every round: {'met' if met else 'NOT met'}")


if __name__ == "__main__":
    flags = [a for a in sys.argv[1:] if a.startswith("--")]
    if set(flags) - {"--default-allocator"}:
        sys.exit(f"unknown option(s) {', '.join(sorted(set(flags) - {'--default-allocator'}))}; known: --default-allocator")
    main(*(int(a) for a in sys.argv[1:] if not a.startswith("--")), default_allocator="--default-allocator" in flags)
