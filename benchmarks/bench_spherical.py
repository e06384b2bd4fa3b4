"""Speed of our S² → SO(3) → SO(3) layers against a straightforward dense implementation.

One training step (forward, backward, Adam step) of ``S2Conv(1, c, 16, 8)`` → ReLU →
``SO3Conv(c, c, 8, 4)`` on a batch of 32 images of 32 × 32, at channel widths c = 3 and 13,
for :mod:`thesislib.spherical.layers` (FFTs over the azimuthal angles, half spectra of real
signals) and :mod:`thesislib.spherical.dense` (the same spectra with every azimuthal sum a dense
matrix product), measured alternately in the same run. e3nn's own primitives, the maintained
peer, are not in this benchmark yet. Target: ours at least 1.2 times faster at c = 13.
Run: ``.venv/bin/python benchmarks/bench_spherical.py [repeats]``.
"""

import sys
import time

import torch

from thesislib.spherical.dense import DenseS2Conv, DenseSO3Conv
from thesislib.spherical.layers import S2Conv, SO3Conv

TARGET_RATIO = 1.2


def stepper(s2, so3, c):
    torch.manual_seed(0)
    net = torch.nn.ModuleList([s2(1, c, 16, 8), so3(c, c, 8, 4)])
    optimiser = torch.optim.Adam(net.parameters(), lr=1e-3)
    x = torch.randn(32, 1, 32, 32)

    def step():
        loss = net[1](torch.relu(net[0](x))).pow(2).mean()
        optimiser.zero_grad(set_to_none=True)
        loss.backward()
        optimiser.step()

    return step


def main(repeats: int = 20) -> None:
    print(f"torch {torch.__version__}, {torch.get_num_threads()} threads; one step = forward + backward + Adam, batch 32")
    ok = True
    for c in (3, 13):
        steps = {"ours": stepper(S2Conv, SO3Conv, c), "dense": stepper(DenseS2Conv, DenseSO3Conv, c)}
        times = {name: [] for name in steps}
        for step in steps.values():
            for _ in range(3):
                step()  # warm-up
        for _ in range(repeats):  # alternate, so both see the same machine load
            for name, step in steps.items():
                start = time.perf_counter()
                step()
                times[name].append(time.perf_counter() - start)
        median = {name: sorted(t)[len(t) // 2] * 1000 for name, t in times.items()}
        ratio = median["dense"] / median["ours"]
        print(f"c = {c:2d}: ours {median['ours']:6.1f} ms, dense {median['dense']:6.1f} ms per step (median of {repeats}); "
              f"dense / ours = {ratio:.2f}")
        if c == 13:
            ok = ratio >= TARGET_RATIO
    print(f"target: dense / ours >= {TARGET_RATIO} at c = 13: {'met' if ok else 'NOT met'}")


if __name__ == "__main__":
    main(*(int(a) for a in sys.argv[1:]))
