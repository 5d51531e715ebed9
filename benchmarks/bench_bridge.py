"""Benchmarks of the Brownian-bridge model; prints figures (no assertions).

    NUMBA_NUM_THREADS=1 python benchmarks/bench_bridge.py            # speed, one core
    python benchmarks/bench_bridge.py --switch                         # combined-sampler crossover
    python benchmarks/bench_bridge.py --langevin-bias                  # gamma_eff / exact vs relax
    python benchmarks/bench_bridge.py --euler-bias                     # why the inner step is MALA

Speed: slope steps per second (samples x length / wall time, best of ``--repeat``)
of ``simulate_bridge`` per potential and method, after a warm-up call (compilation
excluded), against a plain NumPy implementation of the exact method timed in the
same run: rng.standard_normal / rng.laplace / scipy.stats.truncnorm.rvs with a random
sign, then cumsum and pinning.
"""

import argparse
import math
import time

import numba
import numpy as np
from numba import njit
from scipy import stats

from interfacelab.analysis.bridge_theory import slope_variance
from interfacelab.analysis.fit_bridge import fit_bridge
from interfacelab.models import _bridge_kernels, _rng
from interfacelab.models.bridge import simulate_bridge

KT = 0.01
CASES = [
    ("harmonic", {"gamma": 0.02}),
    ("cusp", {"cusp": 0.016}),
    ("combined", {"gamma": 0.02, "cusp": 0.016}),  # a = c / sqrt(gamma kT) = 1.13 (Robert)
    ("combined", {"gamma": 0.04, "cusp": 0.004}),  # a = 0.20 (half-normal rejection)
    ("combined", {"gamma": 0.005, "cusp": 0.032}),  # a = 4.53 (Robert)
]


def _best(func, repeat):
    func()  # warm-up (compilation, caches)
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        func()
        times.append(time.perf_counter() - t0)
    return min(times)


def _pin(steps):
    """NumPy pinned walk: h(y) = S_y - (y / L) S_L from an (S, L) array of slopes."""
    n, length = steps.shape
    h = np.zeros((n, length))
    np.cumsum(steps[:, :-1], axis=1, out=h[:, 1:])
    total = h[:, -1] + steps[:, -1]
    h -= np.arange(length) / length * total[:, None]
    return h


def numpy_bridge(potential, params, length, samples, rng):
    """Plain NumPy/SciPy exact method (the baseline)."""
    shape = (samples, length)
    if potential == "harmonic":
        steps = rng.standard_normal(shape) * math.sqrt(KT / params["gamma"])
    elif potential == "cusp":
        steps = rng.laplace(0.0, KT / params["cusp"], shape)
    else:
        gamma, cusp = params["gamma"], params["cusp"]
        a = cusp / math.sqrt(gamma * KT)
        z = stats.truncnorm.rvs(a, np.inf, size=shape, random_state=rng)
        sign = np.where(rng.random(shape) < 0.5, -1.0, 1.0)
        steps = sign * (z - a) * math.sqrt(KT / gamma)
    return _pin(steps)


def bench_speed(length, samples, lang_samples, repeat):
    print(
        f"numba threads: {numba.get_num_threads()}   L = {length}, S = {samples} "
        f"(langevin S = {lang_samples}, relax = 8, inner_dt = 0.05: 160 MALA steps per step)"
    )
    print(
        f"{'potential':<10} {'params':<28} {'a':>5} {'exact steps/s':>14} {'numpy steps/s':>14} "
        f"{'ratio':>6} {'langevin steps/s':>17}"
    )
    rng = np.random.default_rng(0)
    for potential, params in CASES:
        n = samples * length
        t_exact = _best(
            lambda p=potential, q=params: simulate_bridge(
                p, kt=KT, length=length, samples=samples, seed=1, **q
            ),
            repeat,
        )
        t_numpy = _best(
            lambda p=potential, q=params: numpy_bridge(p, q, length, samples, rng), repeat
        )
        t_lang = _best(
            lambda p=potential, q=params: simulate_bridge(
                p, kt=KT, length=length, samples=lang_samples, seed=1, method="langevin", **q
            ),
            repeat,
        )
        a = (
            params["cusp"] / math.sqrt(params["gamma"] * KT)
            if potential == "combined"
            else math.nan
        )
        label = ", ".join(f"{k}={v}" for k, v in params.items())
        print(
            f"{potential:<10} {label:<28} {a:5.2f} {n / t_exact:14.3e} {n / t_numpy:14.3e} "
            f"{t_numpy / t_exact:6.1f} {lang_samples * length / t_lang:17.3e}"
        )


def bench_switch(length, samples, repeat):
    """Half-normal rejection vs Robert (1995) for the combined slope, by reduced cusp a."""
    print("combined sampler: slope steps/s by a = c / sqrt(gamma kT)")
    print(f"{'a':>6} {'half-normal':>12} {'robert':>12}")
    out = np.empty((samples, length))
    for a in (0.0, 0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.6, 1.0, 2.0):
        alpha = 0.5 * (a + math.sqrt(a * a + 4.0))
        rates = []
        for robert in (False, True):

            def run(robert=robert, a=a, alpha=alpha):
                _bridge_kernels._bridge_exact_combined(
                    out, np.uint64(1), 0, 1.0, a, alpha, robert, *_rng.ZIG_NORMAL, *_rng.ZIG_EXP
                )

            rates.append(samples * length / _best(run, repeat))
        print(f"{a:6.2f} {rates[0]:12.3e} {rates[1]:12.3e}")


def bench_langevin_bias(length, samples):
    """gamma_eff(langevin) / exact finite-L prediction, with its standard error."""
    relaxes = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0)
    print(
        f"langevin bias: gamma_eff / exact, L = {length}, S = {samples}, kT = {KT}, "
        f"inner_dt = 0.05, seed 11"
    )
    print(f"{'potential':<10} " + " ".join(f"{'relax=' + str(r):>15}" for r in relaxes))
    for potential, params in CASES[:3]:
        cells = []
        for relax in relaxes:
            h = simulate_bridge(
                potential,
                kt=KT,
                length=length,
                samples=samples,
                seed=11,
                method="langevin",
                relax=relax,
                **params,
            )
            fit = fit_bridge(h, kt=KT, potential=potential, **params)
            ratio = fit.gamma_eff / fit.prediction
            err = ratio * fit.variance_mean_err / fit.variance_mean
            cells.append(f"{ratio:.3f} +- {err:.3f}")
        print(f"{potential:<10} " + " ".join(f"{c:>15}" for c in cells))
    theory = [f"{_ar1_ratio(math.exp(-r), length):.3f}" for r in relaxes]
    print(
        f"{'OU theory':<10} "
        + " ".join(f"{c:>15}" for c in theory)
        + "   (harmonic, continuous time: slope correlation exp(-relax))"
    )


def _ar1_ratio(rho, length):
    """gamma_eff / exact for AR(1) slopes (correlation rho, started from s = 0) pushed
    through the discrete bridge transition: exact, from the covariance of h = A s."""
    k = np.arange(length)
    var = 1.0 - rho ** (2 * (k + 1))
    i, j = np.meshgrid(k, k, indexing="ij")
    cov = rho ** np.abs(i - j) * var[np.minimum(i, j)]
    a = np.zeros((length, length))
    for y in range(length - 1):
        b = (length - y - 1) / (length - y)
        a[y + 1] = b * a[y]
        a[y + 1, y] += math.sqrt(b)
    profile = np.einsum("yk,kl,yl->y", a, cov, a)
    return ((length**2 - 1) / (6.0 * length)) / profile.mean()


@njit(cache=True)
def _euler_chain_variance(n_steps, dt, kt, gamma, cusp, kn, wn, fn):
    """<s^2> along a plain Euler-Maruyama chain ds = -eps'(s) dt + sqrt(2 kT dt) xi."""
    state = np.empty(4, dtype=np.uint64)
    _rng._seed_stream(np.uint64(3), np.uint64(0), state)
    noise = math.sqrt(2.0 * kt * dt)
    s = 0.0
    acc = 0.0
    for _ in range(n_steps):
        force = -gamma * s - (cusp if s > 0.0 else (-cusp if s < 0.0 else 0.0))
        s += force * dt + noise * _rng._normal(state, kn, wn, fn)
        acc += s * s
    return acc / n_steps


def bench_euler_bias(n_steps):
    """Stationary Var(s) of plain Euler (no Metropolis step) at dt = inner_dt x tau_s."""
    print(f"plain Euler slope variance / exact Var(s), kT = {KT}, {n_steps:.0e} steps per chain")
    print(
        f"{'potential':<10} "
        + " ".join(f"{'dt=' + str(d) + ' tau':>13}" for d in (0.01, 0.05, 0.1))
    )
    for potential, params in CASES[:3]:
        var = slope_variance(potential, kt=KT, method="closed", **params)
        tau = var / KT
        g, c = params.get("gamma", 0.0), params.get("cusp", 0.0)
        cells = [
            _euler_chain_variance(n_steps, d * tau, KT, g, c, *_rng.ZIG_NORMAL) / var
            for d in (0.01, 0.05, 0.1)
        ]
        print(f"{potential:<10} " + " ".join(f"{v:13.4f}" for v in cells))
    print(
        "harmonic exact: 1 / (1 - dt / (2 tau)) = "
        + ", ".join(f"{1 / (1 - d / 2):.4f}" for d in (0.01, 0.05, 0.1))
    )


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--length", type=int, default=1000)
    parser.add_argument("--samples", type=int, default=2000)
    parser.add_argument("--langevin-samples", type=int, default=50)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--threads", type=int, default=1, help="numba threads (default 1)")
    parser.add_argument("--switch", action="store_true", help="combined-sampler crossover")
    parser.add_argument("--langevin-bias", action="store_true", help="bias table vs relax")
    parser.add_argument("--euler-bias", action="store_true", help="plain Euler variance bias")
    parser.add_argument("--euler-steps", type=int, default=100_000_000)
    parser.add_argument("--bias-length", type=int, default=64)
    parser.add_argument("--bias-samples", type=int, default=20000)
    args = parser.parse_args(argv)
    numba.set_num_threads(args.threads)
    if args.switch:
        bench_switch(args.length, args.samples, args.repeat)
    elif args.euler_bias:
        bench_euler_bias(args.euler_steps)
    elif args.langevin_bias:
        bench_langevin_bias(args.bias_length, args.bias_samples)
    else:
        bench_speed(args.length, args.samples, args.langevin_samples, args.repeat)


if __name__ == "__main__":
    main()
